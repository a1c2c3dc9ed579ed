"""A streamed dead-zone sweep of a law, run as ``python -m dzsym.benchmarks.sweep NAME|FILE``: its peak memory.

The draws go through the generated trajectory Function mapped over ``chunk`` draws at a time
(``Function.map`` with threads); after each chunk only a summary per draw is kept (the final
tracking error and the largest ``|x_1|`` (the first state) on the decimated trajectory), the trajectories are
dropped. Printed as JSON on stdout: the peak resident set size of this process
(``VmHWM``; ``resource.getrusage`` where there is no ``/proc``), the peak of Python-side allocations (``tracemalloc``, NumPy arrays
included), the seconds and the summaries' statistics.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
import tracemalloc

import numpy as np

from dzsym.benchmarks.generated import compiled_trajectory
from dzsym.benchmarks.runner import _draws, _steps
from dzsym.codegen.functions import loop_functions
from dzsym.load import load_case

__all__ = ["main", "streamed_sweep"]


def streamed_sweep(case, *, draws: int, t_final: float, dt: float, decimation: int, chunk: int, threads: int,
                   directory, seed: int = 2026) -> dict:
    """Sweep ``draws`` dead zones of a case in chunks, keeping two numbers per draw; see the module."""
    loop = case.require_loop("swept")
    n = _steps(t_final, dt)
    trajectory, compile_seconds = compiled_trajectory(loop_functions(loop), n, decimation, directory)
    chunk = max(1, min(chunk, draws))
    mapped = {chunk: trajectory.map(chunk, "thread", threads)}
    x0 = np.array(loop.initial_state, dtype=float)
    index_x1 = 0
    final_error = np.empty(draws)
    peak_x1 = np.empty(draws)
    tracemalloc.start()
    started = time.perf_counter()
    t_end = n * dt
    x_d_end = float(loop.outputs["x_d"].subs(loop.time, t_end))
    for first in range(0, draws, chunk):
        size = min(chunk, draws - first)
        if size not in mapped:
            mapped[size] = trajectory.map(size, "thread", threads)
        P = _draws(loop, size, seed + first)
        x_final, X = mapped[size](0.0, x0, P, dt)
        x_final, X = np.asarray(x_final), np.asarray(X)  # X: n_states x (size * samples)
        final_error[first:first + size] = x_final[index_x1] - x_d_end
        peak_x1[first:first + size] = np.abs(X[index_x1].reshape(size, -1)).max(axis=1)
        del x_final, X
    seconds = time.perf_counter() - started
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    peak_rss_mib, source = _peak_rss_mib()
    return {
        "draws": draws, "t_final": t_end, "dt": dt, "n_steps": n, "decimation": decimation, "chunk": chunk,
        "threads": threads, "compile_seconds": compile_seconds, "seconds": seconds,
        "ns_per_step": seconds / (draws * n) * 1e9,
        "peak_rss_mib": peak_rss_mib, "peak_rss_source": source, "tracemalloc_peak_mib": traced_peak / 2**20,
        "kept_per_draw": ["final x_1 - x_d", "max |x_1| on the decimated trajectory"],
        "final_error_abs_max": float(np.max(np.abs(final_error))),
        "peak_x1_max": float(np.max(peak_x1)),
        "all_finite": bool(np.all(np.isfinite(final_error)) and np.all(np.isfinite(peak_x1))),
    }


def _peak_rss_mib() -> tuple:
    """This process's peak resident set: ``VmHWM`` of ``/proc/self/status`` where there is one.

    ``ru_maxrss`` is the fallback only: Linux carries it across ``execve``, so in a child started
    from a large parent it reports the parent's size at the fork, not the sweep's.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0, "VmHWM (/proc/self/status)"
    except OSError:
        pass
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return maxrss / (1024.0 if sys.platform != "darwin" else 2.0**20), "ru_maxrss"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dzsym.benchmarks.sweep", description=__doc__)
    parser.add_argument("target", metavar="NAME|FILE")
    parser.add_argument("--draws", type=int, default=10_000)
    parser.add_argument("--t-final", type=float, default=0.5)
    parser.add_argument("--dt", type=float, default=1e-4)
    parser.add_argument("--decimation", type=int, default=10)
    parser.add_argument("--chunk", type=int, default=200)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--directory", required=True)
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args(argv)
    result = streamed_sweep(load_case(args.target), draws=args.draws, t_final=args.t_final, dt=args.dt, decimation=args.decimation,
                            chunk=args.chunk, threads=args.threads, directory=args.directory, seed=args.seed)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
