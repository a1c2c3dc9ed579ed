"""Error against a fine reference versus cost: the adaptive integrator with and without its events,
and the blind fixed-step RK4 given the same time.

For each ``rtol`` of a ladder (``atol = rtol / 100``), the compiled adaptive integrator runs with
its switching surfaces located (and slid on) and without (stepping across them under error control
alone); the hand-written C RK4 (the fastest fixed-step RK4 at hand) then runs at the step that
costs it the same time as the adaptive run with events. Each error is
``max_i |x_i - x_ref_i| / max(1, |x_ref_i|)`` of the final state against the fine reference: the
adaptive integrator with events at ``rtol = 1e-12``, itself compared with the C RK4 at the
benchmark's finest step (reported, so that the reference can be judged).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

__all__ = ["RTOLS", "events_study"]

#: The tolerances of the study (loosest first).
RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)


def _difference(x, y) -> float:
    x, y = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        return float("inf")
    return float(np.max(np.abs(x - y) / np.maximum(1.0, np.abs(y))))


def _timed(call, reps):
    times, value = [], None
    for _ in range(reps):
        started = time.perf_counter()
        value = call()
        times.append(time.perf_counter() - started)
    return float(statistics.median(times)), value


def events_study(adaptive, reference, x0, p, bounds, t_final, *, rk4_check, rtols=RTOLS, reps=5,
                 max_rk4_steps=50_000_000) -> dict:
    """The rows of the study for one loop.

    Parameters
    ----------
    adaptive : AdaptiveIntegrator
    reference : ReferenceLoop
        The hand-written C RK4 of the same loop.
    x0, p : ndarray
    bounds : dict
        The projection sets, ``{state index: (lower, upper)}``.
    t_final : float
    rk4_check : ndarray
        The C RK4's final state at a fine step, to report how far the reference is from it.
    rtols : sequence of float
    reps : int
        Timed repetitions (medians).

    Returns
    -------
    dict
        ``{"reference": {...}, "rows": [{"rtol", "events": {"seconds", "error", "steps", ...},
        "no_events": {...}, "rk4_same_cost": {"dt", "n_steps", "seconds", "error"}}, ...]}``.
    """
    end = np.array([float(t_final)])

    def run(rtol, events):
        result = adaptive.run(x0, p, 0.0, end, rtol=rtol, atol=rtol / 100, projection=bounds, events=events)
        final = result.X[:, -1] if result.code == 0 else np.full_like(x0, np.nan)
        return final, result

    x_ref, fine = run(1e-12, True)
    # the C RK4's cost per step, from a run of about 0.05 s
    probe_steps = 100_000
    per_step, _ = _timed(lambda: reference.run(x0, p, dt=t_final / probe_steps, n_steps=probe_steps), 3)
    per_step /= probe_steps
    rows = []
    for rtol in rtols:
        row = {"rtol": rtol, "atol": rtol / 100}
        for label, events in (("events", True), ("no_events", False)):
            seconds, (final, result) = _timed(lambda: run(rtol, events), reps)  # noqa: B023 - called at once
            row[label] = {"seconds": seconds, "error": _difference(final, x_ref), "code": result.code,
                          "accepted_steps": result.stats["accepted_steps"],
                          "rejected_steps": result.stats["rejected_steps"], "rhs_calls": result.stats["rhs_calls"],
                          "events_located": result.stats["events_located"],
                          "sliding_phases": result.stats["sliding_phases"]}
        n_steps = int(min(max_rk4_steps, max(1, round(row["events"]["seconds"] / per_step))))
        dt = t_final / n_steps
        seconds, (x_rk4, _) = _timed(lambda: reference.run(x0, p, dt=dt, n_steps=n_steps), 3)  # noqa: B023
        row["rk4_same_cost"] = {"dt": dt, "n_steps": n_steps, "seconds": seconds, "error": _difference(x_rk4, x_ref)}
        rows.append(row)
    return {"reference": {"method": "dzsym adaptive with events, rtol 1e-12, atol 1e-14",
                          "accepted_steps": fine.stats["accepted_steps"],
                          "difference_from_fine_c_rk4": _difference(rk4_check, x_ref)},
            "rk4_seconds_per_step": per_step, "rows": rows}
