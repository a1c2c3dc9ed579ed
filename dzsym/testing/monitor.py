"""The runtime monitor (:mod:`dzsym.codegen.monitor`) run along a sampled loop, as the target would run it.

The monitor reads only what the controller reads at each sample ``t_k`` of a sampled run
(:func:`dzsym.simulate.sampled.simulate_sampled`): the measured states, the controller's own states,
its design values and the command it applies over the period. Running it over a run's samples
after the run is the same as running it at each sample during the run (it never acts on the loop).
It is the compiled C of the monitor's Functions (CasADi's virtual machine where no C compiler is
found: the same arithmetic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from dzsym.codegen.build import compile_function
from dzsym.codegen.monitor import monitor_functions
from dzsym.errors import CompilerNotFound, ModelError

__all__ = ["MonitorRun", "compiled_monitor", "out_of_model_runs", "watch_sampled", "with_input_disturbance"]

_COMPILED: dict = {}


@dataclass(frozen=True)
class MonitorRun:
    """What the monitor said along one run: every condition's smallest margin and its first alarm.

    Parameters
    ----------
    conditions : tuple of str
    margins : dict
        ``{condition: smallest margin over the samples}`` (negative: it fired).
    first_alarm : tuple or None
        ``(time, condition)`` of the first sample at which a condition failed.
    samples : int
        The samples the monitor read (after the first).
    """

    conditions: tuple
    margins: dict
    first_alarm: tuple | None
    samples: int

    @property
    def fired(self) -> bool:
        return self.first_alarm is not None

    @property
    def failed(self) -> tuple:
        """The conditions that failed at some sample."""
        return tuple(k for k, m in self.margins.items() if m < 0)

    def __str__(self):
        if self.first_alarm is None:
            closest = min(self.margins, key=self.margins.get)
            return (f"monitor silent over {self.samples} samples (smallest margin {self.margins[closest]:.3g}, "
                    f"{closest})")
        t, condition = self.first_alarm
        return (f"monitor fired at t = {t:.4g} s: {condition} (failed: {', '.join(self.failed)}; "
                f"{self.samples} samples)")

    def as_dict(self) -> dict:
        return {"fired": self.fired, "first_alarm": list(self.first_alarm) if self.first_alarm else None,
                "failed": list(self.failed), "samples": self.samples,
                "margins": {k: float(v) for k, v in self.margins.items()}}


def compiled_monitor(case):
    """``(Monitor, start, step)``: the case's monitor and its two Functions compiled to C (cached)."""
    monitor = monitor_functions(case)
    key = id(monitor)
    hit = _COMPILED.get(key)
    if hit is None or hit[0] is not monitor:
        try:
            start, _ = compile_function(monitor.start)
            step, _ = compile_function(monitor.step)
        except CompilerNotFound:
            start, step = monitor.start, monitor.step
        hit = (monitor, start, step)
        _COMPILED[key] = hit
    return hit


def watch_sampled(case, run) -> MonitorRun:
    """The case's monitor along a sampled ``run`` (a :class:`~dzsym.simulate.integrate.Trajectory` of method
    ``"sampled"``), at each of its sample instants.

    Raises
    ------
    ModelError
        For a run that is not sampled, or a case whose monitor cannot be built (the reason).
    """
    sampled = run.metadata.get("sampled") if run.metadata else None
    if run.method != "sampled" or sampled is None:
        raise ModelError("the runtime monitor reads a sampled run (simulate with --sample-period)")
    monitor, start, step = compiled_monitor(case)
    at = np.arange(0, run.t.size - 1, sampled["substeps"])  # each sample t_k of the controller
    t = run.t[at]
    y = np.vstack([run[name][at] for name in monitor.measured]) if monitor.measured else np.zeros((0, at.size))
    xi = np.vstack([run[name][at] for name in monitor.controller]) if monitor.controller else np.zeros((0, at.size))
    q = np.array([run.parameters[name] for name in monitor.parameters], dtype=float)
    v = run["v"][at]  # the command applied over the period that starts at t_k (held, or one sample late)
    mem = np.asarray(start(t[0], y[:, 0], xi[:, 0], q, v[0])).ravel()
    count = at.size - 1
    if count < 1:
        return MonitorRun(monitor.conditions, {k: math.inf for k in monitor.conditions}, None, 0)
    batch = step.mapaccum(count)
    _, margins, failed = batch(mem, t[None, 1:], y[:, 1:], xi[:, 1:], np.tile(q[:, None], (1, count)), v[None, 1:])
    margins = np.asarray(margins, dtype=float).reshape(len(monitor.conditions), count)
    failed = np.asarray(failed, dtype=float).ravel()
    margins = np.where(np.isnan(margins), -np.inf, margins)
    hits = np.flatnonzero((failed > 0) | (margins.min(axis=0) < 0))
    first = None
    if hits.size:
        k = int(hits[0])
        index = int(failed[k]) - 1 if failed[k] > 0 else int(np.argmin(margins[:, k]))
        first = (float(t[1 + k]), monitor.conditions[index])
    smallest = {name: float(margins[i].min()) for i, name in enumerate(monitor.conditions)}
    return MonitorRun(monitor.conditions, smallest, first, count)


def with_input_disturbance(loop, name: str = "w_disturbance"):
    """``loop`` with an input disturbance ``w`` (a new parameter, 0 by default): the plant receives
    ``u = D(v) + w``, a disturbance beside the dead zone's that no declaration bounds (a run with
    ``|d + w| > rho`` leaves the proof's hypothesis ``|d| <= rho``)."""
    w = sp.Symbol(name, real=True)
    applied = loop.dead_zone.xreplace({loop.command: loop.laws["controller"]["v"]})
    rhs = tuple(sp.sympify(r).xreplace({applied: applied + w}) for r in loop.rhs)
    if rhs == tuple(loop.rhs):
        raise ModelError(f"closed loop {loop.name!r}: no plant rate reads the dead zone's output D(v)")
    return replace(loop, name=f"{loop.name}_disturbed", rhs=rhs, parameters=(*loop.parameters, w),
                   defaults={**loop.defaults, w: 0.0})


def out_of_model_runs(case) -> dict:
    """``{label: (loop, parameters)}``: runs the declaration excludes, each breaking one hypothesis far.

    * ``slope``: the dead zone's slopes a quarter of the lower bound ``m_min`` (its break points the law's);
    * ``break points``: ``b_r``, ``b_l`` six times their bounds' far ends (``|d|`` up to 6 times the largest the
      bounds allow);
    * ``disturbance``: an input disturbance of 3 ``rho`` (``rho``: the case's hypothesis value, else the largest
      ``|d|`` the dead-zone bounds allow, ``m_max max(b_r, -b_l)``).
    """
    bounds = case.bounds
    b_r, b_l, m_r, m_l = (str(p) for p in case.loop.dead_zone_parameters)
    slope = bounds.m[0] / 4
    rho = case.hypothesis_values.get("rho", float(bounds.m[1]) * max(float(bounds.b_r[1]), -float(bounds.b_l[0])))
    disturbed = with_input_disturbance(case.loop)
    return {"slope": (case.loop, {m_r: slope, m_l: slope}),
            "break points": (case.loop, {b_r: 6 * float(bounds.b_r[1]), b_l: 6 * float(bounds.b_l[0])}),
            "disturbance": (disturbed, {str(disturbed.parameters[-1]): 3 * float(rho)})}
