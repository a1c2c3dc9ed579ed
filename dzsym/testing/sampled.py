"""The claimed properties along a sampled run (:mod:`dzsym.simulate.sampled`), and what float32 does to the command.

A sampled run is checked like a continuous one (:func:`dzsym.testing.properties.check_run`), its
numerical error estimated by running the plant again at twice the substeps (the same sample period,
so the same controller): the change of each margin is the error of the integration between samples
(and of the quadratures read on the samples), and a failure within :data:`SAFETY_FACTOR` times it is
``inconclusive``. The sampling itself is not an error: it is what is checked.

``rate`` is not read on a sampled run: it is the pointwise inequality of the continuous law at each
state (what the proof shows, unaffected by sampling), not a property of the sampled loop, whose
``V'`` between samples has no expression in the law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.functions import loop_functions
from dzsym.errors import ModelError, SimulationError
from dzsym.simulate.sampled import simulate_sampled
from dzsym.testing.properties import INCONCLUSIVE, SAFETY_FACTOR, VIOLATED, check_run, combine_outcomes

__all__ = ["NOT_SAMPLED", "CommandDifference", "LargestPeriod", "SampledCheck", "check_sampled", "command_difference", "largest_period", "substeps_for"]

#: Properties not read on a sampled run (see the module's notes).
NOT_SAMPLED = ("rate",)


@dataclass(frozen=True)
class CommandDifference:
    """How far the float32 controller's command is from the float64 one.

    Parameters
    ----------
    along_run : float
        ``max_k |v32_k - v64_k|``: the float32 loop's command against the float64 loop's, both sampled at
        the same period from the same start (rounding, and where the two runs have drifted apart).
    at_same_state : float
        ``max_k |v32(x_k) - v64(x_k)|`` at the float32 run's own samples: the rounding of the command alone.
    time : float
        When ``at_same_state`` is reached.
    scale : float
        ``max_k |v64(x_k)|`` along the float32 run (``at_same_state / scale`` is the relative loss).
    switching : dict
        ``{switching function: its value}`` at that sample: how near the law's switches it was.
    """

    along_run: float
    at_same_state: float
    time: float
    scale: float
    switching: dict

    @property
    def digits_lost(self) -> float:
        """Of float32's ~7.2 decimal digits, those the command loses at its worst sample, relative to its scale."""
        if self.at_same_state <= 0 or self.scale <= 0:
            return 0.0
        return max(0.0, 7.22 + math.log10(self.at_same_state / self.scale))

    def __str__(self):
        near = ", ".join(f"{name} = {value:.3g}" for name, value in self.switching.items())
        return (f"command float32 - float64: {self.at_same_state:.3g} at the same state (rounding alone, at "
                f"t = {self.time:.4g} s, {self.at_same_state / max(self.scale, 1e-300):.2g} of max|v| = {self.scale:.3g}, "
                f"{self.digits_lost:.1f} of float32's 7.2 digits lost{'; switching there: ' + near if near else ''}); "
                f"{self.along_run:.3g} between the float32 and float64 loops")

    def as_dict(self) -> dict:
        return {"along_run": self.along_run, "at_same_state": self.at_same_state, "time": self.time,
                "scale": self.scale, "digits_lost": self.digits_lost, "switching": dict(self.switching)}


@dataclass(frozen=True)
class SampledCheck:
    """What :func:`check_sampled` found: the results and the run they were read on.

    ``command`` compares the float32 command with float64's (``None`` for a float64 controller), and
    ``reference`` holds the float64 loop's results at the same period when the controller is float32.
    """

    results: dict
    run: object
    period: float
    substeps: int
    delay: bool
    precision: str
    skipped: tuple = ()
    command: CommandDifference | None = None
    reference: dict | None = None

    @property
    def outcome(self) -> str:
        return combine_outcomes(r.outcome for r in self.results.values())

    def as_dict(self) -> dict:
        return {"period": self.period, "substeps": self.substeps, "delay": self.delay, "precision": self.precision,
                "outcome": self.outcome, "not_read": list(self.skipped),
                "properties": {k: r.as_dict() for k, r in self.results.items()},
                **({"command": self.command.as_dict()} if self.command is not None else {}),
                **({"float64_properties": {k: r.as_dict() for k, r in self.reference.items()}}
                   if self.reference is not None else {})}


def _decided(coarse, fine):
    results = {}
    for name, result in coarse.items():
        error = abs(result.margin - fine[name].margin)
        error = error if math.isfinite(error) else math.inf
        tolerance = SAFETY_FACTOR * error
        outcome = result.outcome
        if outcome == VIOLATED and math.isfinite(tolerance) and -result.margin <= tolerance:
            outcome = INCONCLUSIVE
        results[name] = replace(result, outcome=outcome, error=error, tolerance=tolerance)
    return results


def substeps_for(case, period: float) -> int:
    """The plant's RK4 steps per period: at most the law's step (``Horizons(dt=...)``) each."""
    dt = case.horizons.dt if case.horizons is not None else period
    return max(1, math.ceil(period / dt - 1e-9))


def _pair(case, wanted, *, period, substeps, **options):
    runs = [simulate_sampled(case.loop, period=period, substeps=n, **options) for n in (substeps, 2 * substeps)]
    checked = [check_run(case, run, properties=wanted) for run in runs]
    return runs[0], _decided(*checked)


def command_difference(case, run, reference) -> CommandDifference:
    """The float32 ``run``'s command against float64's: at its own samples (the double controller evaluated
    there) and against the float64 ``reference`` run of the same period."""
    loop = case.loop
    functions = loop_functions(loop)
    X = np.vstack([run[str(s)] for s in loop.states])
    p = np.asarray([run.parameters[str(q)] for q in loop.parameters])
    n = run.t.size
    (v64,) = evaluate(functions.controller.map(n), run.t[None, :], X, np.tile(p[:, None], (1, n)))
    v64 = np.asarray(v64).ravel()
    sampled = run.metadata["sampled"]
    # the float32 command at each sample instant is the held one there (the first point of each period)
    at = np.arange(0, n, sampled["substeps"])
    gap = np.abs(run["v"][at] - v64[at]) if not sampled["delay"] else np.abs(run["v"][at][1:] - v64[at][:-1])
    worst = int(np.argmax(gap)) if gap.size else 0
    index = int(at[worst])
    switching = {}
    for name, expr in loop.switching.items():
        value = _switching_value(loop, expr, run.t[index], X[:, index], p)
        if value is not None:
            switching[name] = value
    along = float(np.max(np.abs(run["v"] - reference["v"]))) if reference is not None else math.nan
    return CommandDifference(along, float(gap[worst]) if gap.size else 0.0, float(run.t[index]),
                             float(np.max(np.abs(v64))), switching)


def _switching_value(loop, expr, t, x, p):
    values = {loop.time: t, **dict(zip(loop.states, x)), **dict(zip(loop.parameters, p))}
    try:
        return float(expr.xreplace(values))
    except (TypeError, ValueError):
        return None


def check_sampled(case, *, period: float, delay: bool = False, precision: str = "double", parameters=None,
                  initial_state=None, t_final: float | None = None, properties=None) -> SampledCheck:
    """The case's claimed properties along its loop sampled at ``period`` (and the float32 command's error).

    Parameters
    ----------
    case : Case
    period : float
        The sample period ``T``.
    delay : bool
        Apply each command one sample late.
    precision : {"double", "single"}
        The controller's arithmetic; with ``"single"`` the float64 controller is run too, at the same
        period, for :class:`CommandDifference` and the float64 verdicts (``reference``).
    parameters, initial_state : optional
        The draw.
    t_final : float, optional
        The case's check horizon (``Horizons(check=...)``) by default.
    properties : sequence of str, optional
        The case's claimed properties, less :data:`NOT_SAMPLED`, by default.
    """
    case.require_loop("sampled")
    horizons = case.horizons
    if t_final is None:
        if horizons is None:
            raise ModelError(f"case {case.name!r} declares no horizons: pass --t-final")
        t_final = horizons.check or horizons.t_final
    claimed = tuple(case.properties if properties is None else properties)
    wanted = tuple(p for p in claimed if p not in NOT_SAMPLED)
    skipped = tuple(p for p in claimed if p in NOT_SAMPLED)
    substeps = substeps_for(case, period)
    options = {"t_final": t_final, "delay": delay, "parameters": parameters, "initial_state": initial_state,
               "limits": dict(horizons.limits) if horizons is not None else None}
    run, results = _pair(case, wanted, period=period, substeps=substeps, precision=precision, **options)
    command = reference = None
    if precision == "single":
        double_run, reference = _pair(case, wanted, period=period, substeps=substeps, precision="double", **options)
        command = command_difference(case, run, double_run)
    return SampledCheck(results, run, period, substeps, delay, precision, skipped, command, reference)


@dataclass(frozen=True)
class LargestPeriod:
    """What :func:`largest_period` found: the largest period that keeps every property, the next that breaks one.

    ``kept`` is ``None`` when even the finest period tried (the law's step) breaks a property; ``broken``
    is ``None`` when every period up to the horizon keeps them all.
    """

    kept: float | None
    broken: float | None
    broken_by: tuple
    delay: bool
    t_final: float
    checks: int
    draws: int = 1

    def __str__(self):
        hold = "zero-order hold" + (" and one sample of delay" if self.delay else "")
        if self.kept is None:
            return (f"a property breaks at every period tried, down to T = {self.broken:g} s ({', '.join(self.broken_by)}"
                    f"; {hold}, t_final = {self.t_final:g} s)")
        if self.broken is None:
            return f"every property holds up to T = {self.kept:g} s, the whole horizon ({hold})"
        over = f" over {self.draws} draws" if self.draws > 1 else ""
        return (f"largest sample period keeping every property: T = {self.kept:g} s; T = {self.broken:g} s breaks "
                f"{', '.join(self.broken_by)} ({hold}, t_final = {self.t_final:g} s, {self.checks} checks by bisection"
                f"{over})")

    def as_dict(self) -> dict:
        return {"kept": self.kept, "broken": self.broken, "broken_by": list(self.broken_by), "delay": self.delay,
                "t_final": self.t_final, "checks": self.checks, "draws": self.draws}


def largest_period(case, *, delay: bool = False, parameters=None, initial_state=None, t_final: float | None = None,
                   resolution: float = 0.05, below: int = 4, draws=None) -> LargestPeriod:
    """The largest sample period ``T = t_final / n`` at which every property holds on one draw, by bisection.

    The bisection runs on the number of periods ``n`` of the horizon, between the law's step
    (``Horizons(dt=...)``, the finest period, where the sampled loop is nearest the continuous one) and
    the whole horizon, until the two periods are within ``resolution`` of each other (relative); when
    the law's step already breaks one, its halves are tried first, ``below`` times at most. It
    assumes one crossing (a property kept below some period and broken above it); an ``inconclusive``
    check counts as broken. Other draws can break a property at a smaller period: a sweep
    (``dzsym sweep --sample-period``) checks them, and ``draws`` (a sequence of
    ``(parameters, initial_state)``, instead of ``parameters`` and ``initial_state``) bisects over
    several at once: a period keeps the properties when it keeps them on every draw.
    """
    horizons = case.horizons
    if horizons is None:
        raise ModelError(f"case {case.name!r} declares no horizons")
    t_final = t_final if t_final is not None else (horizons.check or horizons.t_final)
    checks = {"count": 0}

    chosen = tuple(draws) if draws is not None else ((parameters, initial_state),)
    if not chosen:
        raise ModelError("largest_period: draws is empty")

    def failing(n):
        checks["count"] += 1
        for drawn, initial in chosen:  # the first draw that breaks a property decides
            try:
                check = check_sampled(case, period=t_final / n, delay=delay, parameters=drawn, initial_state=initial,
                                      t_final=t_final)
            except SimulationError:
                return ("a blow-up",)  # a run that leaves its limits keeps no property
            broken = tuple(k for k, r in check.results.items() if not r.holds)
            if broken:
                return broken
        return ()

    finest = max(1, round(t_final / horizons.dt))
    broken_by = failing(finest)
    breaks_at = None
    for _ in range(below if broken_by else 0):  # the law's step breaks one: smaller periods, halving
        breaks_at, finest = finest, 2 * finest
        found = failing(finest)
        if not found:
            break
        broken_by = found
    else:
        if broken_by:
            return LargestPeriod(None, t_final / finest, broken_by, delay, t_final, checks["count"], len(chosen))
    if breaks_at is None:
        broken_by = failing(1)
        if not broken_by:
            return LargestPeriod(t_final, None, (), delay, t_final, checks["count"], len(chosen))
        breaks_at = 1
    holds_at = finest  # counts of periods: more periods, smaller T
    while holds_at - breaks_at > 1 and holds_at / breaks_at > 1 + resolution:
        middle = max(breaks_at + 1, min(holds_at - 1, round(math.sqrt(holds_at * breaks_at))))
        found = failing(middle)
        if found:
            breaks_at, broken_by = middle, found
        else:
            holds_at = middle
    return LargestPeriod(t_final / holds_at, t_final / breaks_at, broken_by, delay, t_final, checks["count"],
                         len(chosen))
