"""Where to look for violations: the draw space of a case, random draws and a targeted search.

A draw is a point of the unit cube ``[0, 1]^k`` mapped into the case's bounds: the dead zone's
``b_r``, ``b_l`` and common slope ``m`` in its :class:`~dzsym.model.deadzone.DeadZoneBounds`, each
initial state in its ``state_box`` (tied states follow their original), each design value of the
case's ``design_ranges`` in its range, and each estimate in its projection set (or the case's
``estimate_box``). The random search draws points uniformly; the
targeted search minimises the smallest relative margin (:func:`dzsym.testing.properties.relative_margin`)
of the case's properties over the cube with Nelder-Mead (scipy), started from the best of the
dead-zone corners and a few random draws, so it aims at the draws closest to a violation.

Both count simulations: each evaluation is one run (no finer pair; the
sweep rechecks the draws it reports with :func:`~dzsym.testing.properties.check_draw`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from dzsym.errors import ModelError, SimulationError
from dzsym.simulate.integrate import projection_bounds
from dzsym.testing.draws import channel_parameters
from dzsym.testing.properties import check_draw, relative_margin

__all__ = ["Draw", "DrawSpace", "Evaluation", "SearchResult", "search", "SEARCHES"]

#: The searches ``dzsym sweep --search`` knows.
SEARCHES = ("random", "targeted")


@dataclass(frozen=True)
class Draw:
    """One draw: its index, parameter overrides and initial-state overrides, by name."""

    index: int
    parameters: dict
    initial_state: dict

    def replay(self, case_target: str, t_final: float) -> str:
        """The ``dzsym simulate`` command line that reruns this draw."""
        sets = " ".join(f"--set {k}={v!r}" for k, v in self.parameters.items())
        inits = " ".join(f"--init {k}={v!r}" for k, v in self.initial_state.items())
        return f"dzsym simulate {case_target} {sets} {inits} --t-final {t_final:g}".replace("  ", " ")


class DrawSpace:
    """The unit cube of a case's draws: ``to_draw(u)`` maps a point of ``[0, 1]^k`` to a :class:`Draw`.

    Parameters
    ----------
    case : Case
    preset : str, optional
        The preset every draw starts from (the case's own by default).
    """

    def __init__(self, case, *, preset: str | None = None):
        self.case = case
        self.loop = case.require_loop("drawn")
        self.preset = case.preset_values(preset)
        # One (b_r, b_l, m) triple per input channel, each in its own bounds (drawn independently).
        self.channels = channel_parameters(self.loop, case.bounds)
        dims = []
        for (b_r, b_l, m_r, _), bounds in self.channels:
            dims += [(b_r, tuple(map(float, bounds.b_r))), (b_l, tuple(map(float, bounds.b_l))),
                     (m_r, tuple(map(float, bounds.m)))]
        names = [str(s) for s in self.loop.states]
        dims += [(k, (float(lo), float(hi))) for k, (lo, hi) in case.state_box.items()
                 if k in names and k not in case.tied_states]
        self.designs = [k for k in case.design_ranges if k not in self.preset.parameters]
        dims += [(k, tuple(map(float, case.design_ranges[k]))) for k in self.designs]
        self.estimates = list(self.loop.laws["adaptation"])
        self.dimensions = dims
        self.names = tuple(name for name, _ in dims) + tuple(self.estimates)

    @property
    def size(self) -> int:
        return len(self.names)

    def to_draw(self, u, index: int = 0) -> Draw:
        """The draw at ``u`` (clipped into the cube)."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        if u.shape != (self.size,):
            raise ModelError(f"a draw of {self.case.name!r} has {self.size} coordinates {self.names}, not {u.shape}")
        values = {name: lo + float(x) * (hi - lo) for (name, (lo, hi)), x in zip(self.dimensions, u)}
        params = dict(self.preset.parameters)
        for (b_r, b_l, m_r, m_l), _ in self.channels:
            m = values.pop(m_r)
            params.update({b_r: values.pop(b_r), b_l: values.pop(b_l), m_r: m, m_l: m})
        params.update({k: values.pop(k) for k in self.designs})
        init = dict(self.preset.initial_state)
        init.update(values)
        for copy, original in self.case.tied_states.items():
            if original in init:
                init[copy] = init[original]
        sets = {str(self.loop.states[i]): b
                for i, b in projection_bounds(self.loop, self.loop.parameter_vector(params)).items()}
        for estimate, x in zip(self.estimates, u[len(self.dimensions):]):
            lo, hi = sets.get(estimate, self.case.estimate_box)
            init[estimate] = lo + float(x) * (hi - lo)
        return Draw(index, params, init)

    def random(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(size=self.size)

    def corners(self) -> list:
        """The dead-zone corners (``b_r``, ``b_l``, ``m`` at their bounds), other coordinates at the centre.

        With several input channels, every channel takes the same corner of its own bounds.
        """
        out = []
        for corner in _CORNER_ORDER:
            u = np.full(self.size, 0.5)
            u[:3 * len(self.channels)] = corner * len(self.channels)
            out.append(u)
        return out


#: The eight corners of (b_r, b_l, m), ordered so that any first few are spread out (opposite corners first).
_CORNER_ORDER = ((0, 0, 0), (1, 1, 1), (1, 0, 0), (0, 1, 1), (0, 1, 0), (1, 0, 1), (0, 0, 1), (1, 1, 0))


@dataclass(frozen=True)
class Evaluation:
    """One simulated draw: its results (one run, no error estimate) or the blow-up, and its objective."""

    draw: Draw
    results: dict
    objective: float
    error: str = ""

    @property
    def falsifies(self) -> bool:
        """A property failed on this run (or it blew up): a candidate violation, to be confirmed."""
        return self.objective < 0


@dataclass(frozen=True)
class SearchResult:
    """Every evaluation of a search, in order (``simulations`` of them)."""

    search: str
    evaluations: tuple = field(default_factory=tuple)

    @property
    def simulations(self) -> int:
        return len(self.evaluations)

    def first_falsifying(self) -> int | None:
        """The number of simulations up to the first candidate violation (None: none found)."""
        for k, evaluation in enumerate(self.evaluations):
            if evaluation.falsifies:
                return k + 1
        return None


class _Stop(Exception):
    pass


def _evaluate(case, space, u, index, *, t_final, properties, compiled) -> Evaluation:
    draw = space.to_draw(u, index)
    try:
        check = check_draw(case, parameters=draw.parameters, initial_state=draw.initial_state, t_final=t_final,
                           properties=properties, pair=False, compiled=compiled)
    except SimulationError as error:
        return Evaluation(draw, {}, -math.inf, str(error))
    objective = min((relative_margin(r) for r in check.results.values()), default=math.inf)
    return Evaluation(draw, check.results, objective)


def search(case, *, budget: int, seed: int = 0, method: str = "random", t_final: float | None = None,
           properties=None, preset: str | None = None, stop_at_violation=False,
           compiled: bool = True, progress=None) -> SearchResult:
    """Up to ``budget`` simulations of ``case``'s draws, random or aimed at the smallest margin.

    Parameters
    ----------
    case : Case
    budget : int
        Simulations in all.
    seed : int
        The random draws (``numpy.random.default_rng(seed)``, drawn in order: reproducible).
    method : {"random", "targeted"}
        ``targeted``: dead-zone corners and random draws, alternately (a quarter of the budget, at
        most 8), then Nelder-Mead on the smallest relative margin from the best of them, restarted from the
        next best when it converges, until the budget is spent.
    stop_at_violation : bool or callable
        Stop at the first run where a property fails (the falsification study counts simulations),
        or, given ``stop(evaluation) -> bool``, at the first failing run for which it is true (a
        violation confirmed by the finer run).
    progress : callable, optional
        ``progress(evaluation)`` after each simulation.
    """
    from scipy.optimize import minimize  # deferred: scipy is 0.3 s of every dzsym command's start-up

    if method not in SEARCHES:
        raise ModelError(f"search={method!r} must be one of {SEARCHES}")
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise ModelError(f"budget={budget!r} must be an integer >= 1")
    space = DrawSpace(case, preset=preset)
    rng = np.random.default_rng(seed)
    evaluations = []

    def evaluate(u):
        if len(evaluations) >= budget:
            raise _Stop
        result = _evaluate(case, space, u, len(evaluations), t_final=t_final, properties=properties,
                           compiled=compiled)
        evaluations.append(result)
        if progress is not None:
            progress(result)
        if stop_at_violation and result.falsifies and (not callable(stop_at_violation) or stop_at_violation(result)):
            raise _Stop
        return result.objective if math.isfinite(result.objective) else -1e300

    try:
        if method == "random":
            while True:
                evaluate(space.random(rng))
        # Seeds: the dead-zone corners and random draws, alternately, a quarter of the budget (at most 8).
        corners = space.corners()
        seeds = [corners[k // 2] if k % 2 == 0 else space.random(rng) for k in range(max(2, min(8, budget // 4)))]
        starts = [(evaluate(u), u) for u in seeds]
        starts.sort(key=lambda pair: pair[0])
        for _, start in itertools.cycle(starts):
            step = 0.15
            simplex = [start] + [np.clip(start + step * np.eye(space.size)[k] * (1 if start[k] < 0.5 else -1), 0, 1)
                                 for k in range(space.size)]
            minimize(lambda u: evaluate(np.clip(u, 0.0, 1.0)), start, method="Nelder-Mead",
                     options={"initial_simplex": np.array(simplex), "maxfev": budget, "xatol": 1e-4, "fatol": 0.0})
    except _Stop:
        pass
    return SearchResult(method, tuple(evaluations))
