"""A sweep in chunks: in this process, on a local Dask cluster, or on a Dask scheduler; with a store and resume.

:func:`run_chunked_sweep` splits draws ``0 .. samples - 1`` into chunks of ``chunk`` draws (chunk
``c`` holds ``c chunk .. (c + 1) chunk - 1``), runs each chunk where it is told
(:mod:`dzsym.sweep.distributed`), and, with a store (:mod:`dzsym.sweep.store`), writes each
chunk's rows as the chunk finishes, from this process (workers need no access to the store's
folder). Draw ``i`` is the same draw wherever it runs and whatever the chunk size
(:func:`~dzsym.sweep.distributed.draw_rng`), so the three ways give the same rows.

Where the chunks run:

- neither ``workers`` nor ``scheduler`` nor ``client``: in this process, one draw after another
  (the embedded default: no cluster, no network);
- ``workers=K``: a local Dask cluster of ``K`` worker processes with one thread each, on
  127.0.0.1, started for the sweep and closed after it;
- ``scheduler="tcp://host:port"``: an existing Dask cluster (``dask scheduler`` and ``dask worker``);
- ``client``: a ``distributed.Client`` the caller holds (tests, benchmarks).

A lost worker's chunk is run again by Dask elsewhere; its rows are written once (a chunk's file
is replaced, merged by draw index, never appended to). Ctrl-C ends the sweep: the chunks finished
are in the store (in this process, the draws finished in the chunk under way too), the result is
marked ``interrupted``, and ``resume=True`` later completes the store without running any stored
draw again.
"""

from __future__ import annotations

import itertools
import logging
import math
import signal
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

import dzsym
from dzsym.codegen.emit import source_hash
from dzsym.errors import ModelError
from dzsym.files import deferred_interrupt
from dzsym.sweep.distributed import (
    SweepSpec,
    case_payload,
    payload_spec,
    draw_rng,
    prepared,
    rows_table,
    run_chunk,
    run_draws,
    worker_name,
)
from dzsym.sweep.local import Draw, random_draw
from dzsym.sweep.store import ResultsStore, StoreIdentity

__all__ = [
    "DEFAULT_CHUNK",
    "SweepOutcome",
    "SweepProgress",
    "default_chunk",
    "local_cluster",
    "run_chunked_sweep",
]

#: The most draws per chunk when ``chunk`` is not given (Dask's overhead per task is ~1 ms).
DEFAULT_CHUNK = 200
#: Blow-ups kept in the outcome (the store has them all).
KEPT_BLOW_UPS = 10


def default_chunk(samples: int) -> int:
    """Draws per chunk: :data:`DEFAULT_CHUNK`, fewer for small sweeps (at least 8 chunks to share out)."""
    return max(1, min(DEFAULT_CHUNK, math.ceil(samples / 8)))


@dataclass(frozen=True)
class SweepProgress:
    """What a progress callback sees after each draw (in this process) or each chunk (on Dask)."""

    done: int
    total: int
    ran: int
    seconds: float
    worst_margin: float

    @property
    def rate(self) -> float:
        """Draws per second of this run."""
        return self.ran / self.seconds if self.seconds > 0 else 0.0


@dataclass
class SweepOutcome:
    """The outcome of :func:`run_chunked_sweep`: counts, the worst draw of each property, where it ran."""

    case: str
    target: str
    samples: int
    seed: int
    t_final: float
    dt: float
    preset: str | None
    chunk: int
    where: str
    store: str | None = None
    done: int = 0
    ran: int = 0
    skipped: int = 0
    seconds: float = 0.0
    startup_seconds: float = 0.0
    interrupted: bool = False
    worst: dict = field(default_factory=dict)
    violations: dict = field(default_factory=dict)
    checked: dict = field(default_factory=dict)
    blow_ups: int = 0
    blow_up_rows: list = field(default_factory=list)
    workers: dict = field(default_factory=dict)
    parameters: tuple = ()
    initial_state: tuple = ()

    @property
    def holds(self) -> bool:
        return not self.blow_ups and not any(self.violations.values())

    @property
    def rate(self) -> float:
        """Draws per second of this run, after the cluster started (``startup_seconds``)."""
        running = self.seconds - self.startup_seconds
        return self.ran / running if running > 0 else 0.0

    @property
    def worst_margin(self) -> float:
        margins = [m for m, _ in self.worst.values()]
        return min(margins) if margins else float("inf")

    def draw_of(self, row: dict) -> Draw:
        """The :class:`~dzsym.sweep.local.Draw` of a stored row (for its replay command)."""
        return Draw(int(row["draw"]), {k: row[f"set_{k}"] for k in self.parameters},
                    {k: row[f"init_{k}"] for k in self.initial_state})

    def replay(self, row: dict) -> str:
        """The ``dzsym simulate`` command that reruns a stored row's draw."""
        command = self.draw_of(row).replay(self.target, self.t_final)
        return command + (f" --preset {self.preset!r}" if self.preset else "")

    def add(self, table: pa.Table, properties) -> None:
        """Count a table of rows in: the worst margin of each property, violations, blow-ups."""
        self.done += table.num_rows
        for name in properties:
            margins = table.column(f"margin_{name}").to_numpy(zero_copy_only=False).astype(float)
            finite = ~np.isnan(margins)
            if not finite.any():
                continue
            self.checked[name] = self.checked.get(name, 0) + int(finite.sum())
            holds = table.column(f"holds_{name}")
            self.violations[name] = self.violations.get(name, 0) + int(pc.sum(pc.invert(holds.fill_null(True))).as_py()
                                                                     or 0)
            i = int(np.nanargmin(margins))
            if name not in self.worst or margins[i] < self.worst[name][0]:
                self.worst[name] = (float(margins[i]), table.slice(i, 1).to_pylist()[0])
        blown = pc.equal(table.column("verdict"), "blow-up")
        count = int(pc.sum(blown).as_py() or 0)
        if count:
            self.blow_ups += count
            room = KEPT_BLOW_UPS - len(self.blow_up_rows)
            if room > 0:
                self.blow_up_rows.extend(table.filter(blown).slice(0, room).to_pylist())

    def count_worker(self, worker: str, draws: int, compiled: bool, note: str) -> None:
        entry = self.workers.setdefault(worker, {"chunks": 0, "draws": 0, "compiled": compiled, "note": note})
        entry["chunks"] += 1
        entry["draws"] += draws
        entry["compiled"] = entry["compiled"] and compiled
        entry["note"] = entry["note"] or note


def _integer(option: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ModelError(f"{option}={value!r} must be an integer >= {low}")
    return int(value)


def local_cluster(workers: int):
    """A local Dask cluster of ``workers`` processes, one thread each, listening on 127.0.0.1 only.

    Notes
    -----
    Dask's nannies start workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (memory back to the system
    early); a draw allocates and frees its trajectory's arrays, and with that setting each draw
    ran about 1.5x slower on a worker than in this process (measured, 2026-12-14). The workers of
    this cluster keep glibc's default (the variable unset, as Dask's configuration allows).
    """
    import dask  # Dask is imported when a sweep uses it, not by every dzsym command
    from distributed import LocalCluster

    # Ctrl-C is the sweep's to handle (it keeps the finished chunks): the workers are started while
    # SIGINT is ignored, which their processes inherit (Python keeps an ignored SIGINT ignored), so a
    # terminal's Ctrl-C reaches this process only. A Ctrl-C during those seconds of start is dropped.
    ignoring = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if ignoring else None
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
            return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0",
                                # A worker whose scheduler closes under it (Ctrl-C on a loaded machine)
                                # logs its failed heartbeat at ERROR with a traceback; the sweep's own
                                # errors come back through its futures, so only CRITICAL is shown.
                                silence_logs=logging.CRITICAL)
    finally:
        if ignoring:
            signal.signal(signal.SIGINT, previous)


def _connect(scheduler: str, wait: float):
    from distributed import Client  # see local_cluster

    try:
        client = Client(scheduler, timeout=wait)
    except (OSError, TimeoutError, ValueError, TypeError) as error:
        raise ModelError(f"--scheduler {scheduler!r}: no Dask scheduler answered there "
                         f"({type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''})") from None
    try:
        client.wait_for_workers(1, timeout=wait)
    except (TimeoutError, OSError):
        client.close()
        raise ModelError(f"--scheduler {scheduler!r}: the scheduler has no workers (start some with "
                         f"'dask worker {scheduler}')") from None
    return client


def run_chunked_sweep(case, *, samples: int, seed: int = 0, target: str | None = None, t_final: float | None = None,
                      preset: str | None = None, chunk: int | None = None, workers: int | None = None,
                      scheduler: str | None = None, client=None, store=None, resume: bool = False,
                      progress=None, connect_timeout: float = 10.0) -> SweepOutcome:
    """``samples`` draws of ``case`` in chunks, where the arguments say, into an optional store.

    Parameters
    ----------
    case : dzsym.derive.case.Case
    samples, seed : int
        Draws ``0 .. samples - 1`` of seed ``seed`` (each its own generator, so the same rows anywhere).
    target : str, optional
        How the law is named in replay commands (``case.name`` by default).
    t_final : float, optional
        Simulated seconds per draw (``case.horizons.t_final`` by default).
    preset : str, optional
    chunk : int, optional
        Draws per chunk (:func:`default_chunk`); a resumed store keeps its own.
    workers : int, optional
        A local Dask cluster of this many worker processes.
    scheduler : str, optional
        The address of an existing Dask scheduler.
    client : distributed.Client, optional
        A client to use (not closed afterwards).
    store : path-like, optional
        The results store folder (:mod:`dzsym.sweep.store`).
    resume : bool
        Complete the store: run only the draws it lacks (it must be a store of the same law,
        source hash, seed, dzsym version, horizon and preset).
    progress : callable, optional
        ``progress(SweepProgress)`` after each draw (in this process) or chunk (on Dask).

    Returns
    -------
    SweepOutcome
        Over every draw of the store when there is one (the resumed ones too), else over this run's.

    Raises
    ------
    ModelError, StoreError
        Bad arguments or an unusable store, before any draw runs.
    """
    samples = _integer("samples", samples, 1)
    seed = _integer("seed", seed, 0)
    if chunk is not None:
        chunk = _integer("chunk", chunk, 1)
    if workers is not None:
        workers = _integer("workers", workers, 1)
    if sum(x is not None for x in (workers, scheduler, client)) > 1:
        raise ModelError("workers, scheduler and client are exclusive: give one (or none, to run in this process)")
    if resume and store is None:
        raise ModelError("resume needs a store (--store PATH) to resume")
    loop = case.require_loop("swept")
    if case.horizons is None:
        raise ModelError(f"case {case.name!r} declares no horizons: it cannot be swept")
    t_final = float(case.horizons.t_final if t_final is None else t_final)
    dt = float(case.horizons.dt)
    case.preset_values(preset)  # an unknown preset is an error now, not in every worker
    first = random_draw(case, draw_rng(seed, 0), 0, preset=preset)
    digest = source_hash(loop)
    spec = SweepSpec(seed=seed, t_final=t_final, dt=dt, preset=preset, parameters=tuple(first.parameters),
                     initial_state=tuple(first.initial_state), properties=tuple(case.properties), source_hash=digest)
    identity = StoreIdentity(law=case.name, target=target or case.name, source_hash=digest, seed=seed,
                             dzsym_version=dzsym.__version__, t_final=t_final, dt=dt,
                             limits=tuple(sorted((str(k), float(v)) for k, v in dict(case.horizons.limits).items())),
                             preset=preset,
                             chunk=chunk or default_chunk(samples), samples=samples, parameters=spec.parameters,
                             initial_state=spec.initial_state, properties=spec.properties)
    opened = ResultsStore.open(store, identity, resume=resume) if store is not None else None
    try:
        size = opened.identity.chunk if opened is not None else identity.chunk
        where = ("this process" if workers is None and scheduler is None and client is None
                 else f"local Dask cluster, {workers} worker processes" if workers is not None
                 else f"Dask scheduler {scheduler}" if scheduler is not None else "Dask client")
        outcome = SweepOutcome(case.name, identity.target, samples, seed, t_final, dt, preset, size, where,
                               store=None if store is None else str(store), parameters=spec.parameters,
                               initial_state=spec.initial_state)
        stored = opened.stored_draws() if opened is not None else {}
        for number in stored:
            outcome.add(opened.chunk_table(number), spec.properties)
        tasks = _tasks(samples, size, stored)
        outcome.skipped = outcome.done
        started = time.perf_counter()

        def report(pending: int = 0):
            if progress is not None:
                progress(SweepProgress(outcome.done + pending, max(samples, outcome.done), outcome.ran + pending,
                                       time.perf_counter() - started, outcome.worst_margin))

        try:
            if workers is None and scheduler is None and client is None:
                _run_here(case, spec, tasks, opened, outcome, report)
            else:
                _run_on_dask(case, spec, tasks, opened, outcome, report, workers=workers, scheduler=scheduler,
                             client=client, connect_timeout=connect_timeout)
        except KeyboardInterrupt:
            outcome.interrupted = True
        outcome.seconds = time.perf_counter() - started
        return outcome
    finally:
        if opened is not None:
            opened.close()


def _tasks(samples: int, size: int, stored: dict):
    """``(chunk, draw indices)`` of every chunk with draws to run, one at a time: memory does not grow with
    ``samples`` (a billion draws are five million chunks, never a list of them)."""
    for number in range(math.ceil(samples / size)):
        have = stored.get(number, ())
        indices = [i for i in range(number * size, min((number + 1) * size, samples)) if i not in have]
        if indices:
            yield number, indices


#: Chunks in flight on Dask per worker thread: enough to keep each busy, never the whole sweep submitted.
IN_FLIGHT_PER_THREAD = 4


def _take(outcome, opened, spec, number, table, worker, compiled, note):
    if opened is not None:
        with deferred_interrupt():
            opened.write_chunk(number, table)
    outcome.add(table, spec.properties)
    outcome.ran += table.num_rows
    outcome.count_worker(worker, table.num_rows, compiled, note)


def _run_here(case, spec, tasks, opened, outcome, report) -> None:
    ready = prepared(case)
    worker = worker_name()
    for number, indices in tasks:
        rows = []
        try:
            for row in run_draws(ready, spec, number, indices, worker=worker):
                rows.append(row)
                _live(outcome, row, spec)
                report(len(rows))
        except KeyboardInterrupt:
            if rows:  # the draws finished in this chunk are kept too
                _take(outcome, opened, spec, number, rows_table(rows, spec), worker, ready.compiled, ready.note)
            raise
        _take(outcome, opened, spec, number, rows_table(rows, spec), worker, ready.compiled, ready.note)


def _live(outcome, row: dict, spec) -> None:
    """Fold one row's margins into the worst margins (its counts come with its chunk)."""
    for name in spec.properties:
        value = row.get(f"margin_{name}")
        if value is not None and (name not in outcome.worst or value < outcome.worst[name][0]):
            outcome.worst[name] = (float(value), dict(row))


def _run_on_dask(case, spec, tasks, opened, outcome, report, *, workers, scheduler, client, connect_timeout) -> None:
    from distributed import Client, as_completed  # see local_cluster

    started = time.perf_counter()
    cluster = own = None
    try:
        if client is None:
            if workers is not None:
                cluster = local_cluster(workers)
                own = Client(cluster)
            else:
                own = _connect(scheduler, connect_timeout)
            client = own
        key, payload = case_payload(case)
        spec = payload_spec(spec, payload)
        shared = client.scatter(payload, broadcast=True, hash=False)
        outcome.startup_seconds = time.perf_counter() - started
        def submit(task):
            number, indices = task
            return client.submit(run_chunk, shared, key, spec, number, indices, pure=False,
                                 key=f"dzsym-sweep-{key}-{spec.seed}-{number}-{time.monotonic_ns()}")

        threads = sum(client.nthreads().values()) or 1
        window = max(2, IN_FLIGHT_PER_THREAD * threads)
        tasks = iter(tasks)
        pending = [submit(task) for task in itertools.islice(tasks, window)]
        flowing = as_completed(pending)
        try:
            for future in flowing:
                result = future.result()
                pending.remove(future)
                _take(outcome, opened, spec, result.chunk, result.table, result.worker, result.compiled, result.note)
                future.release()
                report()
                for task in itertools.islice(tasks, 1):  # one chunk in for each chunk out
                    pending.append(submit(task))
                    flowing.add(pending[-1])
        except KeyboardInterrupt:
            client.cancel(pending)
            raise
    finally:
        with deferred_interrupt():
            if own is not None:
                own.close(timeout=10)
            if cluster is not None:
                cluster.close(timeout=20)
