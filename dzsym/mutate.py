"""Teeth you can count: mutants of a law, and which stage (proof, properties, sweep) kills each one.

A mutant is one plausible edit of the law as a researcher might mistype it, applied once to the
law's declaration (``case.law``) and rebuilt with ``case.rebuild``, so the edit reaches the proof
and the simulated loop alike. The catalogue is :func:`dzsym.testing.mutants.mutants` (flipped signs,
gains scaled by 1/2 and 2, ``s`` for ``s_eps``, dropped terms, removed projections, zeroed design
values). A design value the declaration forbids is refused by the input checks, and one that breaks
a claim's hypothesis at the design values is reported by
:meth:`~dzsym.derive.case.Case.design_check`: either kills the mutant at the ``inputs`` stage.

An edit whose substitution matches nothing is *not applied* (the catalogue says so) and is neither run
nor scored. Each applied mutant is first compared with the law: one whose loop has the same
right-hand side (equal as sympy writes it; equal values at random points are no reason) is
*equivalent* and is not scored; so is a mutant that survives every stage
while the proof stage *proves* every claim for it (a stronger gain): it is a correct law as far as
the claims go, and no test of them can tell it apart. A removed projection is never equivalent that
way: the pointwise claims hold without it, but the estimates' staying in their sets, which
boundedness along a run rests on, does not. Each equivalent says which of the two reasons it has. The others go through the stages.

A stage that reads runs (properties, states, sweep, harsh) also runs the *unmutated* law on the same
draw, at the same step and horizon, wherever the mutant fails, and counts the kill only where the law
holds there: where the law fails too (a coarse step that blows both up, say), the draw is no
evidence against the edit, and the stage's record says so. Each mutant's loop is named after the run
and the mutant, so what it compiles lands in the cache under its own name; those entries are removed
when the run ends, however it ends (:func:`remove_mutant_libraries`). A stage kills a mutant when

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
import re
import secrets
import shutil
import time
from dataclasses import dataclass, replace
from pathlib import Path

import sympy as sp

from dzsym.codegen.config import DEFAULT_CONFIG, c_basename
from dzsym.derive.derivation import PROVED, REFUTED
from dzsym.errors import DzsymError, IntegratorStalled, ModelError, SimulationError
from dzsym.interrupts import ProcessPool
from dzsym.prove.suite import verify
from dzsym.simulate.integrate import compile_for_few_runs, projection_bounds, simulate
from dzsym.sweep.local import run_sweep
from dzsym.testing.mutants import Mutant, mutants
from dzsym.testing.properties import (CHECK_ATOL, CHECK_METHODS, CHECK_RTOL, CHECK_SAMPLES, INCONCLUSIVE,
                                      STATE_COUNT, VIOLATED, check_case, check_draw, check_rate_at_states,
                                      step_budget)
from dzsym.testing.running import watch_for
from dzsym.testing.strategies import LoopDraw, case_samples, edge_draws

__all__ = ["Mutant", "MutantOutcome", "MutationReport", "STAGES", "SIMULATION_STAGES", "NOT_RUNNABLE", "held_to_sets",
           "percent", "mutants", "run_mutants", "remove_mutant_libraries"]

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
    """What each stage said of one mutant: ``killed``, ``survived``, ``unknown`` or ``skipped`` per stage.

    ``equivalent`` says why the mutant is the law as far as any check can tell (``""`` when it is not);
    ``not_applied`` why the edit changed nothing at all (``""`` when it did). Neither is scored.
    """

    id: str
    operator: str
    description: str
    equivalent: str
    stages: dict
    details: dict
    seconds: float
    not_applied: str = ""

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
        """The mutants that count: applied, and not equivalent to the law."""
        return [o for o in self.outcomes if not o.equivalent and not o.not_applied]

    @property
    def equivalents(self) -> list:
        return [o for o in self.outcomes if o.equivalent]

    @property
    def not_applied(self) -> list:
        """The edits whose substitution matched nothing: no mutant, never scored nor called equivalent."""
        return [o for o in self.outcomes if o.not_applied]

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
                "mutants": len(self.outcomes), "equivalent": len(self.equivalents),
                "not_applied": len(self.not_applied),
                "score": {stage: self.score(stage) for stage in STAGES} | {"any": self.score()},
                "runnable": len(self.runnable), "properties_of_runnable": self.simulation_score,
                "runs_of_runnable": self.score("properties", runnable=True),
                "survivors": [o.id for o in self.survivors],
                "outcomes": [{"id": o.id, "operator": o.operator, "description": o.description,
                              "equivalent": o.equivalent, "not_applied": o.not_applied,
                              "stages": o.stages, "details": o.details,
                              "seconds": round(o.seconds, 2)} for o in self.outcomes]}


# -- the stages ---------------------------------------------------------------------------------------


def _equivalent(original, mutant: Mutant) -> str:
    """Why the mutant's loop is the law's (``""`` when it is not): the same right-hand side and projection,
    as sympy writes them (their difference is 0 as it stands). Equal values at a few points are no
    reason: an edit of ``eps`` in ``sat(s/eps)`` agrees wherever ``|s| > eps`` and changes the law inside
    the boundary layer; a right-hand side written otherwise goes through the stages, and the proof
    decides whether it is a correct law."""
    if mutant.defaults:
        return ""
    loop, base = mutant.case.loop, original.loop
    if loop.projection != base.projection or tuple(loop.states) != tuple(base.states):
        return ""
    if all(a == b or sp.sympify(a - b) == 0 for a, b in zip(loop.rhs, base.rhs)):
        return "the loop's right-hand side is unchanged"
    return ""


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


#: The draws of each law, preset and count, kept for the run: the edge draws solve the design extremes
#: in sympy (about 1.5 s for theorem 1), the same for every mutant.
_DRAWS: dict = {}


def _draws(original, draws: int, preset=None) -> list:
    """What the properties and states stages read a mutant on: the law's edge draws, then ``draws`` of the
    property tests' strategy."""
    key = (id(original), draws, preset)
    hit = _DRAWS.get(key)
    if hit is None or hit[0] is not original:
        hit = (original, [*edge_draws(original, preset=preset), *case_samples(original, draws, seed=0)])
        _DRAWS[key] = hit
    return list(hit[1])


def _runs_fail(original, loop, parameters, initial_state, *, t_final, wanted, method="adaptive") -> str:
    """Why ``loop`` fails the law's claimed properties on one draw (``""`` when every one holds): it blew
    up, or the first property that does not hold; estimates held to the law's sets.

    One run, as the property tests' coarse run: the compiled adaptive integrator at :data:`CHECK_RTOL`,
    :data:`CHECK_ATOL` with the law's claims watched at every accepted step (``method="adaptive"``), or
    RK4 at the law's step; an adaptive run that stalls at a chattering surface is made with RK4 instead.
    """
    run = None
    if method == "adaptive":
        try:
            run = simulate(loop, t_final=t_final, dt=float(t_final) / CHECK_SAMPLES, parameters=parameters,
                           initial_state=initial_state, method="adaptive", rtol=CHECK_RTOL, atol=CHECK_ATOL,
                           watch=watch_for(original, wanted, loop=loop), limits=dict(original.horizons.limits),
                           adaptive_options={"max_steps": step_budget(original, t_final)})
        except IntegratorStalled:
            run = None
        except SimulationError as error:
            return f"a run blew up: {error}"
    if run is None:
        try:
            run = simulate(loop, t_final=t_final, dt=original.horizons.dt, parameters=parameters,
                           initial_state=initial_state, compiled=False, limits=dict(original.horizons.limits))
        except SimulationError as error:
            return f"a run blew up: {error}"
    run = held_to_sets(original, run, parameters)
    failed = [str(r) for r in check_case(original, run, properties=wanted, loop=loop).values() if not r.holds]
    return failed[0] if failed else ""


#: Why the unmutated law fails on each draw a stage read a mutant on (``""``: it holds there), kept for
#: the run: the law is the same for every mutant, so each draw of it is run once per process.
_LAW_ON_DRAWS: dict = {}


def _law_fails(original, stage: str, key, check) -> str:
    """``check()`` (why the unmutated law fails on a draw, ``""`` when it holds), once per law, step, draw
    and stage."""
    key = (stage, id(original.loop), repr(original.horizons), *key)
    if key not in _LAW_ON_DRAWS:
        _LAW_ON_DRAWS[key] = check()
    return _LAW_ON_DRAWS[key]


def _draw_key(parameters: dict, initial_state: dict) -> tuple:
    return tuple(sorted((str(k), float(v)) for k, v in parameters.items())), \
        tuple(sorted((str(k), float(v)) for k, v in dict(initial_state or {}).items()))


def _brief(failure: str) -> str:
    """A failure's first clause, for the record of draws that are no evidence."""
    text = failure.split(" [")[0].split("; reduce the step")[0].split("; numerical error")[0]
    return text if len(text) <= 160 else text[:157] + "..."


def _not_evidence(unscored: list) -> str:
    """What the record says of the draws where the mutant failed but so did the law."""
    if not unscored:
        return ""
    return (f"; {len(unscored)} draw(s) not evidence, the unmutated law fails there too: "
            + "; ".join(unscored[:3]) + ("; ..." if len(unscored) > 3 else ""))


def _properties(original, mutant: Mutant, draws: int, *, t_final=None, preset=None, method="adaptive") -> tuple:
    """The claimed properties along runs of the mutant's loop on the edge draws and ``draws`` random ones; a
    failure kills only on a draw where the unmutated law, run on the same draw, holds every property."""
    wanted = [p for p in original.properties if p != "omega_eps"]
    base = original.preset_values(preset).parameters if preset is not None else {}
    t_final = t_final or original.horizons.check
    chosen = _draws(original, draws, preset)
    unscored = []
    for index, draw in enumerate(chosen):
        failed = _runs_fail(original, mutant.case.loop, {**draw.parameters, **base, **mutant.defaults},
                            draw.initial_state, t_final=t_final, wanted=wanted, method=method)
        if not failed:
            continue
        law_parameters = {**draw.parameters, **base}
        law = _law_fails(original, "runs", (method, t_final, *_draw_key(law_parameters, draw.initial_state)),
                         lambda: _runs_fail(original, original.loop, law_parameters, draw.initial_state,
                                            t_final=t_final, wanted=wanted, method=method))
        if law:
            unscored.append(f"draw {index + 1}: the mutant: {_brief(failed)}; the law: {_brief(law)}")
            continue
        return "killed", f"{failed} (the unmutated law holds on this draw){_not_evidence(unscored)}"
    return "survived", (f"{len(chosen)} draws ({len(chosen) - draws} at the edges), every property held"
                        + (" where the unmutated law holds" if unscored else "") + _not_evidence(unscored))


def _rate_fails(original, draw, *, loop, seed: int) -> tuple:
    """``(outcome, why)`` of the claimed rate at the sampled states of ``draw`` on ``loop``."""
    result = check_rate_at_states(original, draw, loop=loop, seed=seed)
    return result.outcome, ("" if result.holds else str(result))


def _states(original, mutant: Mutant, draws: int) -> tuple:
    """The claimed rate at sampled states of the mutant's loop (:func:`check_rate_at_states`), at the
    parameters of the properties stage's draws; a violation kills only at a draw where the unmutated law
    holds at the same sampled states (an unconfirmed one never kills)."""
    if "rate" not in original.properties:
        return "skipped", "the case claims no rate inequality"
    chosen = _draws(original, draws)
    unscored, unconfirmed = [], []
    for index, draw in enumerate(chosen):
        outcome, failed = _rate_fails(original, LoopDraw({**draw.parameters, **mutant.defaults}, draw.initial_state),
                                      loop=mutant.case.loop, seed=10 * index)
        if not failed:
            continue
        if outcome != VIOLATED:
            unconfirmed.append(f"draw {index + 1}: {failed}")
            continue
        law = _law_fails(original, "states", (index, *_draw_key(draw.parameters, draw.initial_state)), lambda: _rate_fails(
            original, draw, loop=original.loop, seed=10 * index)[1])
        if law:
            unscored.append(f"draw {index + 1}: the mutant: {_brief(failed)}; the law: {_brief(law)}")
            continue
        return "killed", f"{failed} (the unmutated law holds at these states){_not_evidence(unscored)}"
    sampled = f"{len(chosen)} x {len(original.state_spreads)} x {STATE_COUNT} sampled states"
    if unconfirmed:
        return "unknown", f"a violation at {sampled} not confirmed: {unconfirmed[0]}{_not_evidence(unscored)}"
    return "survived", (f"the rate held at {sampled}" + (" where the unmutated law holds" if unscored else "")
                        + _not_evidence(unscored))


def _covered_presets(original) -> list:
    """The case's own values and each preset whose values keep every hypothesis of the claims (a preset
    that breaks one, such as sets that exclude the truth, is outside what the claims cover: the law
    itself may fail there, so a failure there kills nothing)."""
    return [None, *[p for p in original.presets if all(row.holds for row in original.design_check(preset=p))]]


def _harsh(original, mutant: Mutant, draws: int, method="adaptive") -> tuple:
    """A survivor's longer, harsher run: the law's full horizon, under its own values and each preset
    the claims cover (:func:`_covered_presets`); like the properties stage, a failure kills only on a
    draw where the unmutated law holds over the same horizon."""
    notes = []
    for preset in _covered_presets(original):
        outcome, detail = _properties(original, mutant, draws, t_final=original.horizons.t_final, preset=preset,
                                      method=method)
        where = f"preset {preset!r}" if preset else "the law's own values"
        if outcome == "killed":
            return "killed", f"over {original.horizons.t_final:g} s with {where}: {detail}"
        if "not evidence" in detail:
            notes.append(f"with {where}: {detail}")
    return "survived", (f"{original.horizons.t_final:g} s under the law's values and every preset the claims "
                        "cover, every property held" + (" where the unmutated law holds" if notes else "")
                        + "".join(f"; {note}" for note in notes))


def _law_draw_fails(original, draw, *, t_final, properties, method="adaptive") -> str:
    """Why the unmutated law fails a sweep's draw, rechecked as the sweep does (``""`` when it holds)."""
    try:
        check = check_draw(original, parameters=draw.parameters, initial_state=draw.initial_state, t_final=t_final,
                           properties=properties, method=method)
    except SimulationError as error:
        return f"a run blew up: {error}"
    failed = [str(r) for r in check.results.values() if not r.holds]
    return failed[0] if failed else ""


def _sweep(original, mutant: Mutant, samples: int) -> tuple:
    """A short seeded sweep of the mutant; a violated property or a blow-up kills only on a draw where the
    unmutated law, rechecked on the same draw, holds; a failure within the numerical error never kills."""
    loop = mutant.case.loop
    case = mutant.case if not mutant.defaults else replace(mutant.case, loop=replace(loop, defaults={
        **loop.defaults, **{p: v for p in loop.parameters for k, v in mutant.defaults.items() if str(p) == k}}))
    properties = tuple(p for p in original.properties if p != "omega_eps")
    t_final = original.horizons.check
    compile_for_few_runs(case.loop)
    try:
        result = run_sweep(replace(case, properties=properties, horizons=original.horizons), samples=samples,
                           seed=1, t_final=t_final)
    except ModelError as error:  # the sweep's own input checks refuse the edited values
        return "skipped", f"the sweep refuses it: {error}"
    except SimulationError as error:  # a recheck that blew up where the single run did not: no draw to compare
        return "unknown", f"the sweep could not recheck a draw: {error}"
    finally:
        if case.loop is not mutant.case.loop:  # its own loop (the edited design value as a default)
            compile_for_few_runs(case.loop, False)
    failing = [(draw, f"a run blew up: {error}") for draw, error in result.blow_ups]
    failing += [(draw, str(r)) for draw, results in result.failures for r in results.values() if r.outcome == VIOLATED]
    failing += [(w.draw, str(w.result)) for w in result.worst.values() if w.result.outcome == VIOLATED]
    unscored = []
    for draw, failed in failing:
        # The law's values where the mutant's draw carries the edited design value.
        parameters = {k: v for k, v in draw.parameters.items() if k not in mutant.defaults}
        law = _law_fails(original, "sweep", (t_final, *_draw_key(parameters, draw.initial_state)), lambda: _law_draw_fails(
            original, LoopDraw(parameters, draw.initial_state), t_final=t_final, properties=properties))
        if law:
            unscored.append(f"draw {draw.index}: the mutant: {_brief(failed)}; the law: {_brief(law)}")
            continue
        return "killed", f"draw {draw.index}: {failed} (the unmutated law holds on this draw){_not_evidence(unscored)}"
    within = [str(r) for _, results in result.failures for r in results.values() if r.outcome == INCONCLUSIVE]
    if within:
        return "unknown", f"{samples} draws: a property fails within the numerical error: {within[0]}" \
            f"{_not_evidence(unscored)}"
    return "survived", (f"{samples} draws, every property held" + (" where the unmutated law holds" if unscored
                                                                    else "") + _not_evidence(unscored))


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


def _run_one(original, mutant: Mutant, *, draws, samples, settings, every_stage, method="adaptive") -> MutantOutcome:
    started = time.perf_counter()
    stages, details = {}, {}
    if mutant.not_applied:
        return MutantOutcome(mutant.id, mutant.operator, mutant.description, "", {s: "skipped" for s in STAGES},
                             {}, time.perf_counter() - started, not_applied=mutant.not_applied)
    equivalent = "" if isinstance(mutant.case, DzsymError) else _equivalent(original, mutant)
    if equivalent:
        return MutantOutcome(mutant.id, mutant.operator, mutant.description, equivalent,
                             {s: "skipped" for s in STAGES}, {}, time.perf_counter() - started)
    runners = {"inputs": lambda: _inputs(mutant), "proof": lambda: _proof(original, mutant, settings),
               "properties": lambda: _properties(original, mutant, draws, method=method),
               "states": lambda: _states(original, mutant, draws),
               "sweep": lambda: _sweep(original, mutant, samples),
               "harsh": lambda: _harsh(original, mutant, draws, method=method)}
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
        # Every claim is proved for the edited law and no run stage found it failing where the law holds:
        # it is a correct law (a stronger gain, say), and no test of these claims can tell it from the
        # original; it is not scored. A removed projection is not such a law: the pointwise claims do not
        # need it, the bounded estimates along a run do.
        equivalent = ("every claim is proved for the edited law, and the run stages agree (no property fails "
                      "where the law holds): the claims cannot tell it from the law")
    if not isinstance(mutant.case, DzsymError) and mutant.case.loop.name != original.loop.name:
        # The loop's name carries the run's token (for the cache); the record names the law and the mutant.
        details = {k: v.replace(mutant.case.loop.name, f"{original.loop.name} ({mutant.id})") for k, v in details.items()}
    return MutantOutcome(mutant.id, mutant.operator, mutant.description, equivalent, stages, details,
                         time.perf_counter() - started)


#: The mutants a forked worker runs: set in the parent before the pool forks, read by index.
_PENDING: list = []


def _run_pending(index: int) -> MutantOutcome:
    case, mutant, options = _PENDING[index]
    return _run_one(case, mutant, **options)


def run_mutants(case, *, draws: int = 2, samples: int = 3, settings=None, every_stage: bool = True,
                select=None, progress=None, jobs: int = 1, method: str = "adaptive") -> MutationReport:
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
    method : {"adaptive", "rk4"}
        How the properties and harsh stages run the mutant and the law: one watched run of the compiled
        adaptive integrator (the mutants' libraries built at -O1: :func:`~dzsym.simulate.integrate.
        compile_for_few_runs`), or RK4 at the law's step on CasADi's virtual machine. The sweep stage
        runs as ``dzsym sweep`` does, and its rechecks of the law with the same method.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ModelError(f"jobs={jobs!r} must be an integer >= 1")
    if method not in CHECK_METHODS:
        raise ModelError(f"method={method!r} must be one of {CHECK_METHODS}")
    started = time.perf_counter()
    prefix = f"{case.loop.name}_mutant{secrets.token_hex(4)}"
    chosen = [_named(m, prefix) for m in mutants(case) if select is None or select(m)]
    options = {"draws": draws, "samples": samples, "settings": settings, "every_stage": every_stage, "method": method}
    outcomes = []
    _LAW_ON_DRAWS.clear()
    _DRAWS.clear()
    loops = [m.case.loop for m in chosen if not m.not_applied and not isinstance(m.case, DzsymError)
             and m.case.loop is not None]
    for loop in loops:  # each mutant's loop runs a few times: compiling it is most of its cost
        compile_for_few_runs(loop)
    try:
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
    finally:
        _LAW_ON_DRAWS.clear()
        _DRAWS.clear()
        for loop in loops:
            compile_for_few_runs(loop, False)
        remove_mutant_libraries(prefix)
    return MutationReport(case.name, tuple(outcomes), time.perf_counter() - started)


def _named(mutant: Mutant, prefix: str) -> Mutant:
    """The mutant with its loop named ``<prefix>_<id>``: what it compiles lands in the cache under that
    name, and only there, so :func:`remove_mutant_libraries` can take exactly its entries away."""
    if mutant.not_applied or isinstance(mutant.case, DzsymError) or mutant.case.loop is None:
        return mutant
    loop = replace(mutant.case.loop, name=f"{prefix}_{re.sub('[^0-9A-Za-z]', '', mutant.id)}")
    return replace(mutant, case=replace(mutant.case, loop=loop))


def remove_mutant_libraries(prefix: str, cache=None) -> list:
    """Remove the compile cache's entries of the mutants named ``<prefix>_...`` (folders
    ``<stem>-<hash>/``, libraries ``<stem>-<hash>.so`` and their digests); the law's own entries and
    anything else in the folder are another name and stay. Returns what it removed."""
    root = Path(DEFAULT_CONFIG.cache if cache is None else cache)
    stem = c_basename(prefix) + "_"
    removed = []
    try:
        entries = list(root.iterdir())
    except OSError:  # no cache folder (nothing compiled), or one we cannot read: nothing of ours to remove
        return removed
    for entry in entries:
        if not entry.name.startswith(stem):
            continue
        try:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink()
        except OSError:
            continue
        removed.append(entry)
    return removed
