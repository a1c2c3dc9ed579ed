"""A sweep of the sampled loop: the random draws of ``dzsym sweep``, each run with its controller sampled at T.

The draws are the in-process random search's (:class:`~dzsym.sweep.search.DrawSpace` on
``numpy.random.default_rng(seed)``, in order), so draw ``i`` is the same dead zone and initial state
as in ``dzsym sweep NAME --samples N --seed S``; each is checked by
:func:`dzsym.testing.sampled.check_sampled` (its pair of plant integrations), and the worst draw of
each property is kept with the ``dzsym simulate ... --sample-period T`` command that replays it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dzsym.errors import ModelError, SimulationError
from dzsym.sweep.local import Worst
from dzsym.sweep.search import DrawSpace
from dzsym.testing.properties import VIOLATED, combine_outcomes, relative_margin
from dzsym.testing.sampled import check_sampled

__all__ = ["SampledSweep", "sweep_sampled"]


@dataclass(frozen=True)
class SampledSweep:
    """The worst draw of each property over a sampled sweep, and the draws that blew up."""

    case: str
    samples: int
    seed: int
    t_final: float
    period: float
    delay: bool
    precision: str
    worst: dict = field(default_factory=dict)
    blow_ups: tuple = ()
    skipped: tuple = ()
    command: tuple | None = None  # (CommandDifference, Draw) of the largest float32 command error, single only

    @property
    def outcome(self) -> str:
        if self.blow_ups:
            return VIOLATED
        return combine_outcomes(w.result.outcome for w in self.worst.values())

    def replay_options(self) -> str:
        """What a ``dzsym simulate`` replay of a draw adds: the period, the delay and the precision."""
        return (f" --sample-period {self.period:g}" + (" --delay" if self.delay else "")
                + (f" --precision {self.precision}" if self.precision != "double" else ""))


def sweep_sampled(case, *, samples: int, seed: int = 0, period: float, delay: bool = False,
                  precision: str = "double", t_final: float | None = None, preset: str | None = None,
                  progress=None) -> SampledSweep:
    """``samples`` random draws of ``case``, each checked sampled at ``period`` (see the module's notes).

    ``t_final`` is the case's check horizon by default; ``progress(index, draw, results_or_error)``
    is called after each draw.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ModelError(f"samples={samples!r} must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ModelError(f"seed={seed!r} must be an integer >= 0")
    horizons = case.horizons
    t_final = t_final if t_final is not None else (horizons.check or horizons.t_final)
    space = DrawSpace(case, preset=preset)
    rng = np.random.default_rng(seed)
    worst, blow_ups, skipped, command = {}, [], (), None
    for index in range(samples):
        draw = space.to_draw(space.random(rng), index)
        try:
            check = check_sampled(case, period=period, delay=delay, precision=precision, parameters=draw.parameters,
                                  initial_state=draw.initial_state, t_final=t_final)
        except SimulationError as error:
            blow_ups.append((draw, str(error)))
            if progress is not None:
                progress(index, draw, error)
            continue
        skipped = check.skipped
        if check.command is not None and (command is None or check.command.at_same_state > command[0].at_same_state):
            command = (check.command, draw)
        for name, result in check.results.items():
            if name not in worst or relative_margin(result) < relative_margin(worst[name].result):
                worst[name] = Worst(result.margin, result, draw)
        if progress is not None:
            progress(index, draw, check.results)
    return SampledSweep(case.name, samples, seed, t_final, period, delay, precision, worst, tuple(blow_ups), skipped,
                        command)
