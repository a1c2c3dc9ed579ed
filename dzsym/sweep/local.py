"""A sweep in this process: draws of a case's dead zone and initial state, the worst case of each property.

The draws come from :func:`dzsym.sweep.search.search`: uniform random draws, or a search aimed at
the smallest margin (``targeted``). Each draw is one run at the case's ``dt``; then the worst draw of
each property, and every draw where a property failed, is rechecked with the finer run
(:func:`~dzsym.testing.properties.check_draw`), so every reported result carries its margin, its
numerical-error estimate and an outcome that tells a violation from numerical error. A draw where
every property holds on the single run holds: a margin ``>= 0`` is a pass whatever the error.

Draws are reproducible from the seed: draw ``i`` of seed ``S`` is the same on every machine and in
every chunk of a distributed sweep (its own generator, ``numpy.random.default_rng([S, i])``), and every worst case carries its parameters and
initial state, so it can be replayed with ``dzsym simulate``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from html import escape

import numpy as np

from dzsym.derive.notebook import html_table
from dzsym.errors import ModelError, SimulationError
from dzsym.sweep.search import Draw, DrawSpace, search
from dzsym.testing.properties import (
    HOLDS,
    INCONCLUSIVE,
    VIOLATED,
    check_draw,
    combine_outcomes,
    relative_margin,
)

__all__ = ["Draw", "Worst", "SweepResult", "random_draw", "run_sweep"]


@dataclass(frozen=True)
class Worst:
    """The worst draw of one property, rechecked with the finer run: its result and the draw."""

    margin: float
    result: object
    draw: Draw


@dataclass(frozen=True)
class SweepResult:
    """The outcome of :func:`run_sweep`."""

    case: str
    samples: int
    seed: int
    t_final: float
    worst: dict = field(default_factory=dict)
    blow_ups: tuple = ()
    search: str = "random"
    simulations: int = 0
    failures: tuple = ()  # (draw, {name: PropertyResult}) of every draw rechecked as violated or inconclusive
    done: int = 0
    interrupted: bool = False

    @property
    def outcome(self) -> str:
        """``violated`` (a violation or a blow-up), ``inconclusive`` or ``holds``."""
        if self.blow_ups:
            return VIOLATED
        outcomes = [w.result.outcome for w in self.worst.values()]
        outcomes += [r.outcome for _, results in self.failures for r in results.values()]
        return combine_outcomes(outcomes)

    @property
    def holds(self) -> bool:
        return self.outcome == HOLDS

    def _repr_html_(self) -> str:
        """The sweep in a notebook: its outcome and the worst draw of each property with its replay."""
        rows = [[name, w.result.outcome, f"{w.result.margin:.3g}", f"{w.result.error:.2g}", w.draw.index,
                 w.draw.replay(self.case, self.t_final)] for name, w in self.worst.items()]
        head = (f"<p><strong>{escape(self.case)}</strong>: {self.done} of {self.samples} draws ({escape(self.search)} "
                f"search, seed {self.seed}), {self.simulations} simulations, {len(self.blow_ups)} blow-ups: "
                f"<strong>{escape(self.outcome)}</strong>{' (interrupted)' if self.interrupted else ''}</p>")
        return f"<div>{head}{html_table(['property', 'outcome', 'margin', 'error', 'draw', 'replay'], rows)}</div>"


def random_draw(case, rng: np.random.Generator, index: int, *, preset: str | None = None) -> Draw:
    """A dead zone in the case's bounds (equal slopes), states in its box, estimates in their sets."""
    space = DrawSpace(case, preset=preset)
    return space.to_draw(space.random(rng), index)


def run_sweep(case, *, samples: int, seed: int = 0, t_final: float | None = None, preset: str | None = None,
              search_method: str = "random", progress=None) -> SweepResult:
    """``samples`` draws of ``case`` (random or targeted), each simulated and checked; the worst rechecked.

    Parameters
    ----------
    case : dzsym.derive.case.Case
    samples, seed : int
    t_final : float, optional
        Simulated seconds per draw (the case's ``horizons.t_final`` by default).
    preset : str, optional
        The case's preset the draws start from (its own ``preset`` by default).
    search_method : {"random", "targeted"}
    progress : callable, optional
        ``progress(index, draw, results_or_error)`` after each draw.

    Ctrl-C ends the sweep after the draw under way: the result holds the draws finished so far
    (their single runs, not rechecked), with ``interrupted`` set.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ModelError(f"samples={samples!r} must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ModelError(f"seed={seed!r} must be an integer >= 0")
    case.require_loop("swept")
    t_final = case.horizons.t_final if t_final is None else t_final

    finished = []

    def report(evaluation):
        finished.append(evaluation)
        if progress is not None:
            outcome = SimulationError(evaluation.error) if evaluation.error else evaluation.results
            progress(evaluation.draw.index, evaluation.draw, outcome)

    try:
        found = search(case, budget=samples, seed=seed, method=search_method, t_final=t_final, preset=preset,
                       progress=report)
    except KeyboardInterrupt:  # the draws finished so far are the result (single runs, not rechecked)
        worst = {}
        for evaluation in finished:
            for key, result in evaluation.results.items():
                if key not in worst or relative_margin(result) < relative_margin(worst[key].result):
                    worst[key] = Worst(result.margin, result, evaluation.draw)
        blow_ups = tuple((e.draw, e.error) for e in finished if e.error)
        return SweepResult(case.name, samples, seed, t_final, worst, blow_ups, search_method, len(finished),
                           done=len(finished), interrupted=True)
    blow_ups = tuple((e.draw, e.error) for e in found.evaluations if e.error)
    # The worst single-run draw of each property, and every draw where one failed, rechecked with a pair.
    chosen = {}
    for evaluation in found.evaluations:
        for key, result in evaluation.results.items():
            best = chosen.get(key)
            if best is None or relative_margin(result) < relative_margin(best.results[key]):
                chosen[key] = evaluation
    failing = [e for e in found.evaluations if e.results and any(not r.holds for r in e.results.values())]
    rechecked, simulations = {}, found.simulations
    for evaluation in [*chosen.values(), *failing]:
        index = evaluation.draw.index
        if index in rechecked:
            continue
        try:
            check = check_draw(case, parameters=evaluation.draw.parameters,
                               initial_state=evaluation.draw.initial_state, t_final=t_final)
        except SimulationError as error:  # pragma: no cover - the single run did not blow up
            blow_ups += ((evaluation.draw, str(error)),)
            continue
        simulations += check.simulations
        rechecked[index] = check.results
    worst = {}
    for key, evaluation in chosen.items():
        results = rechecked.get(evaluation.draw.index)
        if results and key in results:
            worst[key] = Worst(results[key].margin, results[key], evaluation.draw)
    failures = tuple((e.draw, rechecked[e.draw.index]) for e in failing if e.draw.index in rechecked
                     and any(r.outcome in (VIOLATED, INCONCLUSIVE) for r in rechecked[e.draw.index].values()))
    # A failing draw can be worse than the single-run worst: keep the worst rechecked margin per property.
    for draw, results in failures:
        for key, result in results.items():
            if key not in worst or relative_margin(result) < relative_margin(worst[key].result):
                worst[key] = Worst(result.margin, result, draw)
    return SweepResult(case.name, samples, seed, t_final, worst, blow_ups, search_method, simulations, failures,
                       done=len(found.evaluations))
