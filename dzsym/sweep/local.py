"""A sweep in this process: random draws of a case's dead zone and initial state, the worst case of each property.

Draws are reproducible from the seed: draw ``i`` of seed ``S`` is the same on every machine and in
every chunk of a distributed sweep (its own generator, ``numpy.random.default_rng([S, i])``), and every worst case carries its parameters and
initial state, so it can be replayed with ``dzsym simulate``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dzsym.errors import ModelError, SimulationError
from dzsym.simulate.integrate import projection_bounds, simulate
from dzsym.testing.properties import check_run

__all__ = ["Draw", "Worst", "SweepResult", "random_draw", "run_sweep"]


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


@dataclass(frozen=True)
class Worst:
    """The worst draw of one property: its margin ``measured - allowed`` (positive: violated)."""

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
    done: int = 0
    interrupted: bool = False

    @property
    def holds(self) -> bool:
        return not self.blow_ups and all(w.result.holds for w in self.worst.values())


def random_draw(case, rng: np.random.Generator, index: int, *, preset: str | None = None) -> Draw:
    """A dead zone in the case's bounds (equal slopes), states in its box, estimates in their sets."""
    loop = case.require_loop("swept")
    chosen = case.preset_values(preset)
    bounds = case.bounds
    m = rng.uniform(*map(float, bounds.m))
    params = {**chosen.parameters, "b_r": rng.uniform(*map(float, bounds.b_r)),
              "b_l": rng.uniform(*map(float, bounds.b_l)), "m_r": m, "m_l": m}
    names = [str(s) for s in loop.states]
    init = dict(chosen.initial_state)
    init.update({k: rng.uniform(lo, hi) for k, (lo, hi) in case.state_box.items() if k in names})
    for copy, original in case.tied_states.items():
        if original in init:
            init[copy] = init[original]
    sets = {str(loop.states[i]): b for i, b in projection_bounds(loop, loop.parameter_vector(params)).items()}
    for estimate in loop.laws["adaptation"]:
        init[estimate] = rng.uniform(*sets.get(estimate, case.estimate_box))
    return Draw(index, params, init)


def run_sweep(case, *, samples: int, seed: int = 0, t_final: float | None = None, preset: str | None = None,
              progress=None) -> SweepResult:
    """``samples`` random draws of ``case``, each simulated and checked against its claimed properties.

    Parameters
    ----------
    case : dzsym.derive.case.Case
    samples, seed : int
    t_final : float, optional
        Simulated seconds per draw (the case's ``horizons.t_final`` by default).
    preset : str, optional
        The case's preset the draws start from (its own ``preset`` by default).
    progress : callable, optional
        ``progress(index, draw, results_or_error)`` after each draw.

    Ctrl-C ends the sweep after the draw under way: the result holds the draws finished so far,
    with ``interrupted`` set.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ModelError(f"samples={samples!r} must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ModelError(f"seed={seed!r} must be an integer >= 0")
    loop = case.require_loop("swept")
    t_final = case.horizons.t_final if t_final is None else t_final
    worst, blow_ups, done = {}, [], 0
    try:
        for index in range(samples):
            draw = random_draw(case, np.random.default_rng([seed, index]), index, preset=preset)
            try:
                run = simulate(loop, t_final=t_final, dt=case.horizons.dt, parameters=draw.parameters,
                               initial_state=draw.initial_state)
            except SimulationError as error:
                blow_ups.append((draw, str(error)))
                done += 1
                if progress is not None:
                    progress(index, draw, error)
                continue
            results = check_run(case, run)
            for key, result in results.items():
                margin = result.measured - result.allowed
                if key not in worst or margin > worst[key].margin:
                    worst[key] = Worst(margin, result, draw)
            done += 1
            if progress is not None:
                progress(index, draw, results)
    except KeyboardInterrupt:  # the draws finished so far are the result, marked interrupted
        return SweepResult(case.name, samples, seed, t_final, worst, tuple(blow_ups), done, interrupted=True)
    return SweepResult(case.name, samples, seed, t_final, worst, tuple(blow_ups), done)
