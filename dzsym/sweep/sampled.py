"""A sweep of the sampled loop: the random draws of ``dzsym sweep``, each run with its controller sampled at T.

The draws are the in-process random search's (:class:`~dzsym.sweep.search.DrawSpace` on
``numpy.random.default_rng(seed)``, in order), so draw ``i`` is the same dead zone and initial state
as in ``dzsym sweep NAME --samples N --seed S``; each is checked by
:func:`dzsym.testing.sampled.check_sampled` (its pair of plant integrations), and the worst draw of
each property is kept with the ``dzsym simulate ... --sample-period T`` command that replays it.
With ``monitor=True`` the law's runtime monitor (:mod:`dzsym.codegen.monitor`) watches each draw's
run: an alarm on a draw whose sampled run keeps every property is a false alarm (the draws are in
the declared model), one where a property breaks is the proof's conclusion failing on the target.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dzsym.errors import ModelError, SimulationError
from dzsym.sweep.local import Worst
from dzsym.sweep.search import DrawSpace
from dzsym.testing.monitor import out_of_model_runs, watch_sampled
from dzsym.testing.properties import VIOLATED, combine_outcomes, relative_margin
from dzsym.simulate.sampled import simulate_sampled
from dzsym.testing.properties import check_run
from dzsym.testing.sampled import NOT_SAMPLED, check_sampled, substeps_for

__all__ = ["MonitorSweep", "SampledSweep", "monitor_sweep", "sweep_sampled"]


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
    watched: tuple = ()  # with monitor=True: (Draw, MonitorRun, every property held) per draw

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
                  progress=None, monitor: bool = False) -> SampledSweep:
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
    worst, blow_ups, skipped, command, watched = {}, [], (), None, []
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
        if monitor:
            watched.append((draw, watch_sampled(case, check.run), all(r.holds for r in check.results.values())))
        if check.command is not None and (command is None or check.command.at_same_state > command[0].at_same_state):
            command = (check.command, draw)
        for name, result in check.results.items():
            if name not in worst or relative_margin(result) < relative_margin(worst[name].result):
                worst[name] = Worst(result.margin, result, draw)
        if progress is not None:
            progress(index, draw, check.results)
    return SampledSweep(case.name, samples, seed, t_final, period, delay, precision, worst, tuple(blow_ups), skipped,
                        command, tuple(watched))


@dataclass(frozen=True)
class MonitorSweep:
    """The runtime monitor on a sampled sweep's draws and on the runs the declaration excludes.

    ``false_alarms``: draws that keep every sampled property but made the monitor fire (must be none);
    ``true_alarms``: draws where a property breaks and the monitor fired; ``missed``: draws where a
    property breaks and the monitor stayed silent (what it cannot observe); ``closest``: the smallest
    margin of any condition on a silent draw; ``out_of_model``: ``{label: (MonitorRun, broken properties)}``
    (``(None, (blow-up message,))`` for a run that left its limits before the horizon).
    """

    case: str
    samples: int
    seed: int
    period: float
    t_final: float
    conditions: tuple
    false_alarms: tuple
    true_alarms: tuple
    missed: tuple
    blow_ups: int
    closest: float
    out_of_model: dict
    outcome: str = ""  # the sampled properties' combined outcome over the draws

    def as_dict(self) -> dict:
        return {"outcome": self.outcome, "samples": self.samples, "seed": self.seed, "period": self.period, "t_final": self.t_final,
                "conditions": list(self.conditions), "false_alarms": list(self.false_alarms),
                "true_alarms": list(self.true_alarms), "missed": list(self.missed), "blow_ups": self.blow_ups,
                "closest": self.closest,
                "out_of_model": {k: ({**run.as_dict(), "broken": list(broken)} if run is not None else
                                     {"fired": False, "blow_up": broken[0]})
                                 for k, (run, broken) in self.out_of_model.items()}}

    def __str__(self):
        detected = [k for k, (run, _) in self.out_of_model.items() if run is not None and run.fired]
        return (f"{len(self.false_alarms)} false alarms on {self.samples} draws at T = {self.period:g} s "
                f"({len(self.true_alarms)} alarms where a sampled property breaks, {len(self.missed)} such draws "
                f"unseen); out of the model: {len(detected)} of {len(self.out_of_model)} detected"
                + (f" ({', '.join(detected)})" if detected else ""))


def monitor_sweep(case, *, samples: int, seed: int = 0, period: float, t_final: float | None = None) -> MonitorSweep:
    """The monitor on ``samples`` random draws of ``case`` sampled at ``period`` and on
    :func:`~dzsym.testing.monitor.out_of_model_runs`, each over ``t_final`` (the check horizon by default)."""
    horizons = case.horizons
    t_final = t_final if t_final is not None else (horizons.check or horizons.t_final)
    swept = sweep_sampled(case, samples=samples, seed=seed, period=period, t_final=t_final, monitor=True)
    false_alarms, true_alarms, missed, closest = [], [], [], float("inf")
    for draw, run, held in swept.watched:
        if run.fired and held:
            false_alarms.append(draw.index)
        elif run.fired:
            true_alarms.append(draw.index)
        elif not held:
            missed.append(draw.index)
        if not run.fired:
            closest = min(closest, min(run.margins.values()))
    outside = {}
    limits = dict(horizons.limits) if horizons is not None else None
    for label, (loop, parameters) in out_of_model_runs(case).items():
        try:
            run = simulate_sampled(loop, t_final=t_final, period=period, substeps=substeps_for(case, period),
                                   parameters=parameters, limits=limits)
        except SimulationError as error:
            outside[label] = (None, (str(error),))
            continue
        from_run = check_run(case, run, properties=[p for p in case.properties if p not in NOT_SAMPLED], loop=loop)
        outside[label] = (watch_sampled(case, run), tuple(k for k, r in from_run.items() if not r.holds))
    conditions = swept.watched[0][1].conditions if swept.watched else ()
    return MonitorSweep(case.name, samples, seed, period, t_final, conditions, tuple(false_alarms),
                        tuple(true_alarms), tuple(missed), len(swept.blow_ups), closest, outside, swept.outcome)
