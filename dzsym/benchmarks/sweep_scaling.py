"""How a sweep scales: draws per second in this process, on 1 and on 2 local Dask workers, Dask's
overhead per task, and the peak memory of a long sweep with a store (``dzsym bench --sweep-scaling``).

Each throughput is measured on warm workers (the case unpickled and its C compiled by a first,
untimed sweep), over the same draws, so the three are comparable; the machine's load
(``os.getloadavg()``) is recorded before and after each, since the machine may be shared. The
overhead per task is the wall time per task of ``tasks`` empty tasks (no-op functions, and chunks
of zero draws, which also look up the worker's case). The peak memory is that of a separate
``dzsym sweep --store`` process (its own ``VmHWM``), in this process's way: the draws in one process,
each chunk's rows written and dropped.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from dzsym.codegen.emit import source_hash
from dzsym.sweep.distributed import SweepSpec, case_payload, payload_spec, run_chunk
from dzsym.sweep.runner import local_cluster, run_chunked_sweep

__all__ = ["ScalingConfig", "QUICK_SCALING", "FULL_SCALING", "format_scaling", "sweep_scaling", "task_overhead",
           "store_peak_memory"]


@dataclass(frozen=True)
class ScalingConfig:
    """Draws and horizons of :func:`sweep_scaling`."""

    draws: int = 2000
    t_final: float = 0.1
    chunk: int = 100
    tasks: int = 1000
    memory_draws: int = 100_000
    memory_t_final: float = 0.01
    repeats: int = 3


FULL_SCALING = ScalingConfig()
QUICK_SCALING = ScalingConfig(draws=300, chunk=25, tasks=300, memory_draws=5000, repeats=1)


def _noop(i):
    return i


def _load() -> list:
    return [round(x, 2) for x in os.getloadavg()]


def _timed(case, config, **where) -> dict:
    load_before = _load()
    outcome = run_chunked_sweep(case, samples=config.draws, seed=11, t_final=config.t_final, chunk=config.chunk,
                                **where)
    return {"draws": outcome.ran, "seconds": outcome.seconds - outcome.startup_seconds,
            "draws_per_second": outcome.rate, "load_before": load_before, "load_after": _load(),
            "compiled_workers": sum(1 for w in outcome.workers.values() if w["compiled"]),
            "workers": len(outcome.workers)}


def task_overhead(client, case, *, tasks: int) -> dict:
    """Seconds per task of ``tasks`` no-op tasks and of as many empty chunks, on ``client``'s workers."""
    started = time.perf_counter()
    client.gather(client.map(_noop, range(tasks), pure=False))
    noop = (time.perf_counter() - started) / tasks
    key, payload = case_payload(case)
    shared = client.scatter(payload, broadcast=True, hash=False)
    loop = case.require_loop("swept")
    spec = payload_spec(SweepSpec(seed=0, t_final=0.01, dt=case.horizons.dt, preset=None, parameters=(), initial_state=(),
                                  properties=tuple(case.properties), source_hash=source_hash(loop)), payload)
    client.gather(client.map(run_chunk, [shared] * 4, [key] * 4, [spec] * 4, range(4), [[]] * 4, pure=False))
    started = time.perf_counter()
    client.gather(client.map(run_chunk, [shared] * tasks, [key] * tasks, [spec] * tasks, range(tasks),
                             [[]] * tasks, pure=False))
    empty = (time.perf_counter() - started) / tasks
    return {"tasks": tasks, "noop_ms_per_task": noop * 1e3, "empty_chunk_ms_per_task": empty * 1e3}


def store_peak_memory(target: str, *, draws: int, t_final: float) -> dict:
    """Peak RSS (``VmHWM``) of ``dzsym sweep TARGET --samples draws --t-final t_final --store`` in a subprocess."""
    with tempfile.TemporaryDirectory(prefix="dzsym-sweep-memory-") as folder:
        store = Path(folder) / "store"
        command = [sys.executable, "-m", "dzsym.cli", "sweep", target, "--samples", str(draws), "--t-final",
                   f"{t_final:g}", "--store", str(store), "--json"]
        load_before = _load()
        started = time.perf_counter()
        completed = subprocess.run(command, capture_output=True, text=True, check=False)
        seconds = time.perf_counter() - started
        if completed.returncode not in (0, 1):
            return {"error": completed.stderr.strip().splitlines()[-1] if completed.stderr.strip() else "failed"}
        summary = json.loads(completed.stdout)
        files = list(store.glob("chunk-*.parquet"))
        size = sum(f.stat().st_size for f in files)
    return {"draws": summary["done"], "t_final": t_final, "seconds": seconds, "draws_per_second": summary["draws_per_second"],
            "peak_rss_mib": summary["peak_rss_mib"], "store_mib": size / 2**20, "chunk_files": len(files),
            "load_before": load_before, "load_after": _load()}


def _median_entry(entries: list) -> dict:
    ordered = sorted(entries, key=lambda e: e["draws_per_second"])
    middle = dict(ordered[len(ordered) // 2])
    middle["repeats_draws_per_second"] = [e["draws_per_second"] for e in entries]
    middle["load_before"], middle["load_after"] = entries[0]["load_before"], entries[-1]["load_after"]
    return middle


def sweep_scaling(case, target: str, config: ScalingConfig = FULL_SCALING, *, progress=print) -> dict:
    """Every figure of the module's list, as a dictionary.

    The three throughputs are measured ``config.repeats`` times, interleaved (this process, 1
    worker, 2 workers, again), both clusters up and warm throughout; the median of each is reported.
    """
    from distributed import Client  # Dask is imported when the benchmark runs

    results = {"law": case.name, "config": dict(config.__dict__), "cpu_count": os.cpu_count(),
               "load_start": _load()}
    progress(f"sweep scaling: warming up ({case.name})")
    run_chunked_sweep(case, samples=4, seed=11, t_final=config.t_final)
    with local_cluster(1) as one, Client(one) as client_1, local_cluster(2) as two, Client(two) as client_2:
        clients = {"dask_1": client_1, "dask_2": client_2}
        for count, client in enumerate(clients.values(), 1):
            run_chunked_sweep(case, samples=4 * count, seed=11, t_final=config.t_final, chunk=1, client=client)
        measured = {"local": [], "dask_1": [], "dask_2": []}
        for repeat in range(config.repeats):
            for key in measured:
                progress(f"sweep scaling: {config.draws} draws, {key}, repeat {repeat + 1} of {config.repeats}")
                where = {"client": clients[key]} if key in clients else {}
                measured[key].append(_timed(case, config, **where))
        for key, entries in measured.items():
            results[key] = _median_entry(entries)
        progress(f"sweep scaling: Dask overhead per task ({config.tasks} tasks)")
        results["overhead"] = task_overhead(client_2, case, tasks=config.tasks)
    one_rate, two_rate = results["dask_1"]["draws_per_second"], results["dask_2"]["draws_per_second"]
    local_rate = results["local"]["draws_per_second"]
    results["scaling_1_to_2"] = two_rate / one_rate if one_rate > 0 else None
    results["dask_1_vs_local"] = one_rate / local_rate if local_rate > 0 else None
    progress(f"sweep scaling: peak memory of a {config.memory_draws}-draw sweep with --store")
    results["memory"] = store_peak_memory(target, draws=config.memory_draws, t_final=config.memory_t_final)
    results["load_end"] = _load()
    return results


def format_scaling(results: dict) -> str:
    """The scaling figures as a few lines of text."""
    lines = [f"sweep scaling ({results['law']}, {results['config']['draws']} draws of "
             f"{results['config']['t_final']:g} s, chunks of {results['config']['chunk']}; {results['cpu_count']} cores)"]
    for key, label in (("local", "this process"), ("dask_1", "1 Dask worker"), ("dask_2", "2 Dask workers")):
        entry = results[key]
        repeats = ", ".join(f"{r:.0f}" for r in entry["repeats_draws_per_second"])
        lines.append(f"  {label:<16}{entry['draws_per_second']:>8.0f} draws/s  (median of {repeats}; load "
                     f"{entry['load_before'][0]:.2f} -> {entry['load_after'][0]:.2f}; compiled on "
                     f"{entry['compiled_workers']} of {entry['workers']})")
    if results.get("scaling_1_to_2"):
        lines.append(f"  scaling 1 -> 2 workers: {results['scaling_1_to_2']:.2f}x; 1 worker / this process: "
                     f"{results['dask_1_vs_local']:.2f}")
    overhead = results["overhead"]
    lines.append(f"  Dask overhead per task ({overhead['tasks']} tasks, 2 workers): no-op {overhead['noop_ms_per_task']:.2f} ms, "
                 f"empty chunk {overhead['empty_chunk_ms_per_task']:.2f} ms")
    memory = results["memory"]
    if "error" in memory:
        lines.append(f"  memory: failed: {memory['error']}")
    else:
        lines.append(f"  {memory['draws']}-draw sweep of {memory['t_final']:g} s with --store: peak RSS "
                     f"{memory['peak_rss_mib']:.0f} MiB, {memory['seconds']:.0f} s ({memory['draws_per_second']:.0f} draws/s), "
                     f"store {memory['store_mib']:.1f} MiB in {memory['chunk_files']} files; load "
                     f"{memory['load_before'][0]:.2f} -> {memory['load_after'][0]:.2f}")
    return "\n".join(lines)
