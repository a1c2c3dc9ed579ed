"""The commands users run, timed as a user runs them: each a fresh ``dzsym`` process, its wall time and
peak memory, against the targets of issue 27, in one run (``dzsym bench --commands``).

Each command runs in its own child process (``python -m dzsym.cli ...``, the cache of compiled
libraries shared and warmed by a first, untimed run of the same command), and ``os.wait4`` gives that
child's own resource use: the peak resident set size (``ru_maxrss``) and its CPU seconds, beside the
wall time. A target is met when the wall time (and, where one is set, the peak memory) is under it;
``ratio`` is the wall time over the target, so a ratio below 1 is met, and comparable between runs on
a loaded machine only beside ``cpu_seconds`` and the load average, which the results carry.

The per-draw cost of a sweep is compared with the integrator's own run of the same law in the same
process (:func:`per_draw_ratio`): the seconds of one draw of ``dzsym sweep`` (startup left out: the
difference of two sweeps, N and 2N draws) over the seconds of one watched adaptive run.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np

from dzsym.simulate.integrate import simulate
from dzsym.sweep.local import run_sweep
from dzsym.testing.properties import CHECK_ATOL, CHECK_RTOL, CHECK_SAMPLES
from dzsym.testing.running import watch_for

__all__ = ["COMMANDS", "QUICK_COMMANDS", "CommandTarget", "per_draw_ratio", "run_commands", "time_command"]


@dataclass(frozen=True)
class CommandTarget:
    """A command line (after ``dzsym``), the wall time it should stay under, and optionally a peak memory."""

    label: str
    arguments: tuple
    seconds: float
    peak_mib: float | None = None
    exit_codes: tuple = (0,)
    warm: bool = True


#: Issue 27's targets, on 2 cores.
COMMANDS = (
    CommandTarget("simulate jasim_t2, 200 s, every property", ("simulate", "jasim_t2", "--t-final", "200", "--json"),
                  1.0, 300.0),
    CommandTarget("sweep sato2005, 1000 draws", ("sweep", "sato2005", "--samples", "1000", "--seed", "0"), 10.0,
                  exit_codes=(0, 1, 2)),
    CommandTarget("check of every bundled law", ("check", "--out", "{tmp}/check"), 15.0, exit_codes=(0, 1, 2)),
    # not warmed: the mutants' libraries leave the cache when a run ends (the law's is warm from check)
    CommandTarget("mutate jasim_t1", ("mutate", "jasim_t1", "--json", "--jobs", "2"), 60.0, exit_codes=(0, 1),
                  warm=False),
    CommandTarget("verify of every bundled claim", ("verify",), 5.0, exit_codes=(0, 1, 2)),
)
#: The quick set: the commands that take seconds.
QUICK_COMMANDS = tuple(c for c in COMMANDS if c.arguments[0] in ("simulate", "sweep", "verify"))


def time_command(arguments, *, cwd=None, timeout: float = 1800.0) -> dict:
    """Run ``python -m dzsym.cli ARGUMENTS`` as a child and return its wall seconds, CPU seconds, peak RSS
    (MiB, the child's own: ``os.wait4``) and exit code."""
    command = [sys.executable, "-m", "dzsym.cli", *arguments]
    started = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=cwd)
    deadline = started + timeout
    while True:
        pid, status, usage = os.wait4(child.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            child.kill()
            pid, status, usage = os.wait4(child.pid, 0)
            break
        time.sleep(0.01)
    wall = time.perf_counter() - started
    child.returncode = os.waitstatus_to_exitcode(status)
    error = child.stderr.read().decode(errors="replace") if child.stderr else ""
    return {"command": "dzsym " + " ".join(arguments), "wall_seconds": wall,
            "cpu_seconds": usage.ru_utime + usage.ru_stime, "peak_rss_mib": usage.ru_maxrss / 1024.0,
            "exit_code": child.returncode, "stderr_tail": error.strip()[-400:]}


def run_commands(targets=COMMANDS, *, directory, progress=print) -> list:
    """Each target's command, once untimed (compiling what it needs into the cache; unless it says not to)
    and once timed."""
    rows = []
    for target in targets:
        arguments = tuple(a.replace("{tmp}", str(directory)) for a in target.arguments)
        progress(f"[commands] dzsym {' '.join(arguments)}" + (" (a first run warms the cache)" if target.warm else ""))
        if target.warm:
            time_command(arguments)
        measured = time_command(arguments)
        wall, peak = measured["wall_seconds"], measured["peak_rss_mib"]
        ran = measured["exit_code"] in target.exit_codes
        met = ran and wall < target.seconds and (target.peak_mib is None or peak < target.peak_mib)
        rows.append({"label": target.label, **measured, "target_seconds": target.seconds,
                     "target_peak_mib": target.peak_mib, "ratio": wall / target.seconds,
                     "memory_ratio": None if target.peak_mib is None else peak / target.peak_mib,
                     "met": bool(met), "ran": ran})
    return rows


def per_draw_ratio(case, *, draws: int = 200, t_final: float | None = None) -> dict:
    """Seconds per draw of :func:`dzsym.sweep.local.run_sweep` (the difference of ``draws`` and ``2 draws``,
    so startup and the rechecks of the worst draws cancel only in part: both sweeps recheck theirs) over the
    seconds of one watched adaptive run of the same law (the median of 20), in this process."""
    t_final = case.horizons.check if t_final is None else t_final
    watch = watch_for(case, tuple(case.properties))
    run_sweep(case, samples=2, seed=0, t_final=t_final)  # compiled, warm

    def one_run():
        begun = time.perf_counter()
        simulate(case.loop, t_final=t_final, dt=t_final / CHECK_SAMPLES, method="adaptive", rtol=CHECK_RTOL,
                 atol=CHECK_ATOL, watch=watch, limits=dict(case.horizons.limits))
        return time.perf_counter() - begun

    run = float(np.median([one_run() for _ in range(20)]))
    timed = {}
    for count in (draws, 2 * draws):
        begun = time.perf_counter()
        run_sweep(case, samples=count, seed=0, t_final=t_final)
        timed[count] = time.perf_counter() - begun
    per_draw = (timed[2 * draws] - timed[draws]) / draws
    return {"law": case.name, "t_final": t_final, "seconds_per_run": run, "seconds_per_draw": per_draw,
            "ratio": per_draw / run, "target": 3.0, "met": per_draw / run <= 3.0,
            "sweep_seconds": {str(k): v for k, v in timed.items()}}
