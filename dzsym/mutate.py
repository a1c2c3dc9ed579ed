"""Teeth you can count: mutants of a law, and which stage (proof, properties, sweep) kills each one.

A mutant is one plausible edit of the law as a researcher might mistype it, applied once to the
law's declaration (``case.law``) and rebuilt with ``case.rebuild``, so the edit reaches the proof
and the simulated loop alike. The catalogue is :func:`dzsym.testing.mutants.mutants` (flipped signs,
gains scaled by 1/2 and 2, ``s`` for ``s_eps``, dropped terms, removed projections, zeroed design
values). A design value the declaration forbids is refused by the input checks, and one that breaks
a claim's hypothesis at the design values is reported by
:meth:`~dzsym.derive.case.Case.design_check`: either kills the mutant at the ``inputs`` stage.

Each mutant is first compared with the law: a mutant whose loop has the same right-hand side (equal
expressions, or equal values at random points) is *equivalent* and is not scored; so is a mutant
that survives every stage while the proof stage *proves* every claim for it (a stronger gain): it is
a correct law as far as the claims go, and no test of them can tell it apart. A removed projection
is never equivalent that way: the pointwise claims hold without it, but the estimates' staying in
their sets, which boundedness along a run rests on, does not. The others go
through the stages; a stage kills a mutant when

- ``proof``: a claim the law proves is refuted, with a confirmed counterexample (an ``unknown`` does
  not kill);
- ``properties``: a claimed property fails on one of a few random draws (the property tests'
  strategy) or on the three edge draws (:func:`~dzsym.testing.strategies.edge_draws`: the largest
  dead-zone disturbance, the design values at the edges of their hypotheses, estimates at the ends
  of their sets), or the run blows up. The claim's rate is read at every sample of the *mutant's*
  loop (``rate``), and the estimates are held to the *law's* projection sets, so removing a
  projection does not remove what it is checked against. It runs on every mutant whose loop can
  run, those the input checks refuse included, so its score stands on its own;
- ``states``: the claimed rate fails at one of the states sampled at the same draws' parameters
  (:func:`~dzsym.testing.properties.check_rate_at_states`: the state boxes widened 1, 3 and 10
  times unless the case says otherwise, estimates in their sets, any time), confirmed at 30 digits.
  The rate inequality is pointwise, and a run spends most of its time in the boundary layer, where
  every term a mistyped update law adds to ``V'`` vanishes; like ``properties`` it tests the
  simulated loop alone, and "properties alone" counts both;
- ``sweep``: a claimed property fails on one of a few seeded random draws of the sweep;
- ``harsh``: only for a mutant every earlier stage let through: the properties stage again over the
  law's full horizon, under the law's own values and each preset whose values keep the claims'
  hypotheses (a preset outside them, such as projection sets that exclude the truth, is where the
  law itself may fail, so a failure there would kill nothing).
"""

from __future__ import annotations

import math
import multiprocessing
import random
import time
from dataclasses import dataclass, replace

import sympy as sp

from dzsym.derive.derivation import PROVED, REFUTED
from dzsym.errors import DzsymError, ModelError, SimulationError
from dzsym.interrupts import ProcessPool
from dzsym.prove.suite import verify
from dzsym.simulate.integrate import projection_bounds, simulate
from dzsym.sweep.local import run_sweep
from dzsym.testing.mutants import Mutant, mutants
from dzsym.testing.properties import STATE_COUNT, check_case, check_rate_at_states
from dzsym.testing.strategies import LoopDraw, case_samples, edge_draws

__all__ = ["Mutant", "MutantOutcome", "MutationReport", "STAGES", "SIMULATION_STAGES", "NOT_RUNNABLE", "held_to_sets",
           "percent", "mutants", "run_mutants"]

#: The stages, in the order they run on a mutant (a later stage runs only on survivors of ``--all``).
STAGES = ("inputs", "proof", "properties", "states", "sweep", "harsh")
#: The stages that test the simulated loop alone, without the proof: what "properties alone" counts.
SIMULATION_STAGES = ("properties", "states")
#: The detail of a simulation stage skipped because the mutant's loop refuses its values.
NOT_RUNNABLE = "the loop cannot run these values"


def percent(score) -> str:
    """A score as a whole percentage, ``"-"`` where there is none (no scored mutant: NaN)."""
    return "-" if score is None or math.isnan(score) else f"{100 * score:.0f}%"


@dataclass(frozen=True)
class MutantOutcome:
    """What each stage said of one mutant: ``killed``, ``survived``, ``unknown`` or ``skipped`` per stage."""

    id: str
    operator: str
    description: str
    equivalent: str
    stages: dict
    details: dict
    seconds: float

    @property
    def killed(self) -> bool:
        return any(v == "killed" for v in self.stages.values())


@dataclass(frozen=True)
class MutationReport:
    """The outcomes of every mutant of one case, and the score of each stage."""

    case: str
    outcomes: tuple
    seconds: float

    @property
    def scored(self) -> list:
        return [o for o in self.outcomes if not o.equivalent]

    @property
    def runnable(self) -> list:
        """The scored mutants whose loop can run at all (a value the loop refuses cannot be simulated)."""
        return [o for o in self.scored if o.details.get("properties") != NOT_RUNNABLE]

    def score(self, stage=None, *, runnable: bool = False) -> float:
        """The fraction of non-equivalent mutants killed (by ``stage``, by any of the stages ``stage`` names
        when it is a tuple, or by any stage); with ``runnable``, of those whose loop can run (the share
        a simulation stage can be asked to kill)."""
        scored = self.runnable if runnable else self.scored
        if not scored:
            return math.nan
        stages = (stage,) if isinstance(stage, str) else stage
        killed = [o for o in scored if (o.killed if stages is None else any(o.stages.get(s) == "killed" for s in stages))]
        return len(killed) / len(scored)

    @property
    def simulation_score(self) -> float:
        """What the property checks kill alone (along runs, or at sampled states), of the mutants whose loop
        can run: :data:`SIMULATION_STAGES`."""
        return self.score(SIMULATION_STAGES, runnable=True)

    @property
    def survivors(self) -> list:
        return [o for o in self.scored if not o.killed]

    def as_dict(self) -> dict:
        return {"case": self.case, "seconds": round(self.seconds, 2),
                "mutants": len(self.outcomes), "equivalent": len(self.outcomes) - len(self.scored),
                "score": {stage: self.score(stage) for stage in STAGES} | {"any": self.score()},
                "runnable": len(self.runnable), "properties_of_runnable": self.simulation_score,
                "runs_of_runnable": self.score("properties", runnable=True),
                "survivors": [o.id for o in self.survivors],
                "outcomes": [{"id": o.id, "operator": o.operator, "description": o.description,
                              "equivalent": o.equivalent, "stages": o.stages, "details": o.details,
                              "seconds": round(o.seconds, 2)} for o in self.outcomes]}


# -- the stages ---------------------------------------------------------------------------------------


def _equivalent(original, mutant: Mutant, points: int = 6) -> str:
    """Why the mutant's loop is the law's (``""`` when it is not)."""
    if mutant.defaults:
        return ""
    loop, base = mutant.case.loop, original.loop
    if tuple(loop.rhs) == tuple(base.rhs) and loop.projection == base.projection:
        return "the loop's right-hand side is unchanged"
    if loop.projection != base.projection or tuple(loop.states) != tuple(base.states):
        return ""
    rng = random.Random(0)
    for _ in range(points):
        point = {base.time: rng.uniform(0, 10), **{s: rng.uniform(-2, 2) for s in base.states},
                 **{p: float(base.defaults[p]) * rng.uniform(0.8, 1.25) for p in base.parameters}}
        for a, b in zip(loop.rhs, base.rhs):
            if abs(complex(sp.sympify(a - b).xreplace(point).evalf())) > 1e-9:
                return ""
    return f"the loop's right-hand side is unchanged at {points} random points"


def _proof(original, mutant: Mutant, settings) -> tuple:
    proved = {c.id for d in original.realized for c in d.claims if c.expect == PROVED}
    pairs = [(d, replace(c, expect=PROVED)) for d in mutant.case.realized for c in d.claims if c.id in proved]
    if not pairs:
        return "skipped", "no claim the law proves"
    verdicts = verify(pairs, settings=settings)
    refuted = [v.claim_id for v in verdicts if v.verdict == REFUTED and v.counterexample]
    if refuted:
        return "killed", f"{', '.join(refuted)} refuted with a confirmed counterexample"
    unknown = [v.claim_id for v in verdicts if v.verdict != PROVED]
    return ("unknown", f"{', '.join(unknown)} undecided") if unknown else ("survived", "every claim still proved")


def held_to_sets(original, run, parameters):
    """The run held to the law's projection sets (not the mutant's)."""
    bounds = projection_bounds(original.loop, original.loop.parameter_vector(parameters))
    sets = {str(original.loop.states[i]): b for i, b in bounds.items()}
    return replace(run, metadata={**run.metadata, "projection": sets})


def _draws(original, draws: int, preset=None) -> list:
    """What the properties and states stages read a mutant on: the law's edge draws, then ``draws`` of the
    property tests' strategy."""
    return [*edge_draws(original, preset=preset), *case_samples(original, draws, seed=0)]


def _properties(original, mutant: Mutant, draws: int, *, t_final=None, preset=None) -> tuple:
    case = mutant.case
    wanted = [p for p in original.properties if p != "omega_eps"]
    base = original.preset_values(preset).parameters if preset is not None else {}
    chosen = _draws(original, draws, preset)
    for draw in chosen:
        parameters = {**draw.parameters, **base, **mutant.defaults}
        try:
            run = simulate(case.loop, t_final=t_final or case.horizons.check, dt=case.horizons.dt,
                           parameters=parameters, initial_state=draw.initial_state, compiled=False)
        except SimulationError as error:
            return "killed", f"a run blew up: {error}"
        run = held_to_sets(original, run, parameters)
        failed = [str(r) for r in check_case(original, run, properties=wanted, loop=case.loop).values()
                  if not r.holds]
        if failed:
            return "killed", failed[0]
    return "survived", f"{len(chosen)} draws ({len(chosen) - draws} at the edges), every property held"


def _states(original, mutant: Mutant, draws: int) -> tuple:
    """The claimed rate at sampled states of the mutant's loop (:func:`check_rate_at_states`), at the
    parameters of the properties stage's draws."""
    if "rate" not in original.properties:
        return "skipped", "the case claims no rate inequality"
    chosen = _draws(original, draws)
    for index, draw in enumerate(chosen):
        result = check_rate_at_states(original, LoopDraw({**draw.parameters, **mutant.defaults}, draw.initial_state),
                                      loop=mutant.case.loop, seed=10 * index)
        if not result.holds:
            return "killed", str(result)
    return "survived", f"the rate held at {len(chosen)} x {len(original.state_spreads)} x {STATE_COUNT} sampled states"


def _covered_presets(original) -> list:
    """The case's own values and each preset whose values keep every hypothesis of the claims (a preset
    that breaks one, such as sets that exclude the truth, is outside what the claims cover: the law
    itself may fail there, so a failure there kills nothing)."""
    return [None, *[p for p in original.presets if all(row.holds for row in original.design_check(preset=p))]]


def _harsh(original, mutant: Mutant, draws: int) -> tuple:
    """A survivor's longer, harsher run: the law's full horizon, under its own values and each preset
    the claims cover (:func:`_covered_presets`)."""
    for preset in _covered_presets(original):
        outcome, detail = _properties(original, mutant, draws, t_final=original.horizons.t_final, preset=preset)
        if outcome == "killed":
            where = f"preset {preset!r}" if preset else "the law's own values"
            return "killed", f"over {original.horizons.t_final:g} s with {where}: {detail}"
    return "survived", (f"{original.horizons.t_final:g} s under the law's values and every preset the claims "
                        "cover, every property held")


def _sweep(original, mutant: Mutant, samples: int) -> tuple:
    case = mutant.case if not mutant.defaults else replace(
        mutant.case, loop=replace(mutant.case.loop, defaults={
            **mutant.case.loop.defaults,
            **{p: v for p in mutant.case.loop.parameters for k, v in mutant.defaults.items() if str(p) == k}}))
    try:
        result = run_sweep(replace(case, properties=tuple(p for p in original.properties if p != "omega_eps")),
                           samples=samples, seed=1, t_final=case.horizons.check)
    except SimulationError as error:
        return "killed", f"a run blew up: {error}"
    except ModelError as error:  # the sweep's own input checks refuse the edited values
        return "skipped", f"the sweep refuses it: {error}"
    if result.blow_ups:
        return "killed", f"{len(result.blow_ups)} of {samples} draws blew up"
    failed = [str(w.result) for w in result.worst.values() if not w.result.holds]
    return ("killed", failed[0]) if failed else ("survived", f"{samples} draws, every property held")


def _runnable(mutant: Mutant) -> bool:
    if isinstance(mutant.case, DzsymError):
        return False
    try:
        mutant.case.loop.parameter_vector(mutant.defaults)
    except ModelError:
        return False
    return True


def _inputs(mutant: Mutant) -> tuple:
    if isinstance(mutant.case, DzsymError):
        return "killed", f"the builders refuse it: {mutant.case}"
    try:
        mutant.case.loop.parameter_vector(mutant.defaults)
    except ModelError as error:
        return "killed", f"refused before any run: {error}"
    broken = [row for row in mutant.case.design_check(mutant.defaults) if not row.holds]
    if broken:
        return "killed", f"the design values break a hypothesis: {broken[0]}"
    return "survived", "accepted"


def _run_one(original, mutant: Mutant, *, draws, samples, settings, every_stage) -> MutantOutcome:
    started = time.perf_counter()
    stages, details = {}, {}
    equivalent = "" if isinstance(mutant.case, DzsymError) else _equivalent(original, mutant)
    if equivalent:
        return MutantOutcome(mutant.id, mutant.operator, mutant.description, equivalent,
                             {s: "skipped" for s in STAGES}, {}, time.perf_counter() - started)
    runners = {"inputs": lambda: _inputs(mutant), "proof": lambda: _proof(original, mutant, settings),
               "properties": lambda: _properties(original, mutant, draws),
               "states": lambda: _states(original, mutant, draws),
               "sweep": lambda: _sweep(original, mutant, samples),
               "harsh": lambda: _harsh(original, mutant, draws)}
    for stage in STAGES:
        if stage == "harsh" and any(v == "killed" for v in stages.values()):
            stages[stage], details[stage] = "skipped", "killed by an earlier stage"
            continue
        if stage == "proof" and mutant.defaults:  # a design value is not part of the pointwise derivation
            stages[stage], details[stage] = "skipped", "a design value: the derivation keeps it symbolic"
            continue
        if any(v == "killed" for v in stages.values()) and not every_stage:
            stages[stage], details[stage] = "skipped", "already killed"
            continue
        if stage != "inputs" and (isinstance(mutant.case, DzsymError) or (stage != "proof" and not _runnable(mutant))):
            stages[stage], details[stage] = "skipped", NOT_RUNNABLE
            continue
        stages[stage], details[stage] = runners[stage]()
    keeps_sets = isinstance(mutant.case, DzsymError) or mutant.case.loop.projection == original.loop.projection
    if stages.get("proof") == "survived" and keeps_sets and not any(v == "killed" for v in stages.values()):
        # Every claim is proved for the edited law: it is a correct law (a stronger gain, say), and no
        # test of these claims can tell it from the original; it is not scored. A removed projection is
        # not such a law: the pointwise claims do not need it, the bounded estimates along a run do.
        equivalent = "every claim is proved for the edited law: the claims cannot tell it from the law"
    return MutantOutcome(mutant.id, mutant.operator, mutant.description, equivalent, stages, details,
                         time.perf_counter() - started)


#: The mutants a forked worker runs: set in the parent before the pool forks, read by index.
_PENDING: list = []


def _run_pending(index: int) -> MutantOutcome:
    case, mutant, options = _PENDING[index]
    return _run_one(case, mutant, **options)


def run_mutants(case, *, draws: int = 2, samples: int = 3, settings=None, every_stage: bool = True,
                select=None, progress=None, jobs: int = 1) -> MutationReport:
    """Every mutant of ``case`` through the stages; see the module notes.

    Parameters
    ----------
    case : Case
        With ``law`` and ``rebuild``.
    draws, samples : int
        Random draws of the properties stage and of the sweep stage.
    settings : ProverSettings, optional
    every_stage : bool
        Run every stage on every mutant (the per-stage scores); otherwise stop at the first kill.
    select : callable, optional
        ``select(mutant) -> bool``: only these mutants.
    progress : callable, optional
        ``progress(outcome)`` after each mutant, in catalogue order.
    jobs : int
        Mutants run in this many forked processes (each mutant's stages are independent of the
        others'); the outcomes come back in catalogue order whatever order the workers finish in.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ModelError(f"jobs={jobs!r} must be an integer >= 1")
    started = time.perf_counter()
    chosen = [m for m in mutants(case) if select is None or select(m)]
    options = {"draws": draws, "samples": samples, "settings": settings, "every_stage": every_stage}
    outcomes = []
    if jobs == 1 or len(chosen) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        for mutant in chosen:
            outcomes.append(_run_one(case, mutant, **options))
            if progress is not None:
                progress(outcomes[-1])
    else:
        _PENDING[:] = [(case, m, options) for m in chosen]
        try:
            with ProcessPool(min(jobs, len(chosen)), multiprocessing.get_context("fork")) as pool:
                for outcome in pool.map(_run_pending, range(len(chosen))):
                    outcomes.append(outcome)
                    if progress is not None:
                        progress(outcome)
        finally:
            _PENDING.clear()
    return MutationReport(case.name, tuple(outcomes), time.perf_counter() - started)
