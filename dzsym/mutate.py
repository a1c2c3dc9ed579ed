"""Teeth you can count: mutants of a law, and which stage (proof, properties, sweep) kills each one.

A mutant is one plausible edit of the law as a researcher might mistype it, applied once to the
law's declaration (``case.law``) and rebuilt with ``case.rebuild``, so the edit reaches the proof
and the simulated loop alike. The catalogue (:func:`mutants`):

- ``flip``: the sign of each update law (estimates, observer) and of each additive term of the command;
- ``scale``: each design gain of the law multiplied by 1/2 and by 2, in one law at a time (the
  command, or one update law): "eps changed in one place" is one of them;
- ``swap``: ``s`` for ``s_eps`` in each update law;
- ``drop``: each additive term of an update law, one at a time;
- ``unproject``: each projection removed (the rate without its switch, the set dropped);
- ``zero``: each design value of the loop set to 0 (a value the declaration forbids is refused by
  the input checks, and one that breaks a claim's hypothesis at the design values is reported by
  :meth:`~dzsym.derive.case.Case.design_check`: either kills the mutant at the ``inputs`` stage).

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
  strategy), or the run blows up; the estimates are held to the *law's* projection sets, so
  removing a projection does not remove what it is checked against;
- ``sweep``: a claimed property fails on one of a few seeded random draws of the sweep;
- ``harsh``: only for a mutant every earlier stage let through: the properties stage again over the
  law's full horizon and under each of its presets (the paper's tighter projection sets among them).
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass, field, replace

import sympy as sp

from dzsym.derive.derivation import PROVED, REFUTED
from dzsym.errors import DzsymError, ModelError, SimulationError
from dzsym.model.filtered_error import sat
from dzsym.prove.suite import verify
from dzsym.simulate.integrate import projection_bounds, simulate
from dzsym.sweep.local import run_sweep
from dzsym.testing.properties import check_case
from dzsym.testing.strategies import case_samples

__all__ = ["Mutant", "MutantOutcome", "MutationReport", "STAGES", "held_to_sets", "mutants", "run_mutants"]

#: The stages, in the order they run on a mutant (a later stage runs only on survivors of ``--all``).
STAGES = ("inputs", "proof", "properties", "sweep", "harsh")


@dataclass(frozen=True)
class Mutant:
    """One edit of a law: its id, what it changes, and the mutated case (or the loop defaults it changes)."""

    id: str
    operator: str
    description: str
    case: object
    defaults: dict = field(default_factory=dict)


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

    def score(self, stage: str | None = None) -> float:
        """The fraction of non-equivalent mutants killed (by ``stage``, or by any stage)."""
        scored = self.scored
        if not scored:
            return math.nan
        killed = [o for o in scored if (o.killed if stage is None else o.stages.get(stage) == "killed")]
        return len(killed) / len(scored)

    @property
    def survivors(self) -> list:
        return [o for o in self.scored if not o.killed]

    def as_dict(self) -> dict:
        return {"case": self.case, "seconds": round(self.seconds, 2),
                "mutants": len(self.outcomes), "equivalent": len(self.outcomes) - len(self.scored),
                "score": {stage: self.score(stage) for stage in STAGES} | {"any": self.score()},
                "survivors": [o.id for o in self.survivors],
                "outcomes": [{"id": o.id, "operator": o.operator, "description": o.description,
                              "equivalent": o.equivalent, "stages": o.stages, "details": o.details,
                              "seconds": round(o.seconds, 2)} for o in self.outcomes]}


# -- the catalogue ------------------------------------------------------------------------------------


def _terms(expr) -> tuple:
    return sp.Add.make_args(sp.sympify(expr))


def _unprojected(rate):
    """``Piecewise((r, inside), (0, True))`` -> ``r``; anything else unchanged."""
    rate = sp.sympify(rate)
    if isinstance(rate, sp.Piecewise) and len(rate.args) == 2 and rate.args[1].expr == 0:
        return rate.args[0].expr
    return None


def _tuning_errors(expr) -> dict:
    """``{s - eps sat(s/eps): s}`` for every tuning error in ``expr``."""
    found = {}
    for node in sp.preorder_traversal(sp.sympify(expr)):
        if isinstance(node, sat):
            numerator, denominator = sp.fraction(sp.together(node.args[0]))
            found[numerator - denominator * node] = numerator
    return found


def _laws(law) -> dict:
    """The pieces of a law that can be edited: ``{label: expression}``."""
    pieces = {"command": law.command}
    pieces.update({f"rate of {e}": r for e, r in law.estimates.items()})
    pieces.update({f"rate of {z}": r for z, r in law.observer.items()})
    return pieces


def _with_piece(law, label, expr):
    if label == "command":
        return replace(law, command=expr)
    for group in ("estimates", "observer"):
        rates = dict(getattr(law, group))
        for state in rates:
            if label == f"rate of {state}":
                rates[state] = expr
                return replace(law, **{group: rates})
    raise ModelError(f"the law has no piece {label!r}")


def _law_mutants(case) -> list:
    law = case.law
    edits = []  # (operator, description, law)
    pieces = _laws(law)
    for label, expr in pieces.items():
        if label != "command":
            edits.append(("flip", f"{label} with the wrong sign", _with_piece(law, label, -expr)))
    terms = _terms(law.command)
    if len(terms) > 1:
        for index, term in enumerate(terms):
            flipped = sp.Add(*[-t if i == index else t for i, t in enumerate(terms)])
            edits.append(("flip", f"command term {term} with the wrong sign", _with_piece(law, "command", flipped)))
    for gain in law.design:
        for label, expr in pieces.items():
            if gain in sp.sympify(expr).free_symbols:
                for factor in (sp.Rational(1, 2), sp.Integer(2)):
                    scaled = sp.sympify(expr).xreplace({gain: factor * gain})
                    edits.append(("scale", f"{gain} times {factor} in the {label}", _with_piece(law, label, scaled)))
    for label, expr in pieces.items():
        if label == "command":
            continue
        swapped = sp.sympify(expr).xreplace(_tuning_errors(expr))
        if _tuning_errors(expr):
            edits.append(("swap", f"s instead of s_eps in the {label}", _with_piece(law, label, swapped)))
        inner = _unprojected(expr) if _unprojected(expr) is not None else sp.sympify(expr)
        factors = _terms(inner)
        if len(factors) > 1:
            for index, term in enumerate(factors):
                kept = sp.Add(*[t for i, t in enumerate(factors) if i != index])
                dropped = expr.func(*[(kept, c) if e == inner else (e, c) for e, c in expr.args]) \
                    if isinstance(expr, sp.Piecewise) else kept
                edits.append(("drop", f"term {term} dropped from the {label}", _with_piece(law, label, dropped)))
    for state, rate in law.estimates.items():
        plain = _unprojected(rate)
        if plain is not None:
            sets = {k: v for k, v in law.estimate_sets.items() if k != state}
            edited = replace(_with_piece(law, f"rate of {state}", plain), estimate_sets=sets)
            edits.append(("unproject", f"the projection of {state} removed", edited))
    found = []
    for index, (operator, description, mutated) in enumerate(edits):
        try:
            rebuilt = case.rebuild(mutated)
        except DzsymError as error:  # a mutant the builders refuse: report it, never crash the harness
            rebuilt = error
        found.append(Mutant(f"{operator}-{index + 1}", operator, description, rebuilt))
    return found


def mutants(case) -> list:
    """Every mutant of the catalogue (see the module notes) for a case with a law and a rebuild."""
    if case.law is None or case.rebuild is None or case.loop is None:
        raise ModelError(f"case {case.name!r} declares no law to mutate: give its Case law=... and rebuild=... "
                         "(the class A and B builders make both; see docs/examples/first_order.py)")
    found = _law_mutants(case)
    for parameter in case.law.design:
        if parameter in case.loop.defaults and float(case.loop.defaults[parameter]) != 0.0:
            found.append(Mutant(f"zero-{len(found) + 1}", "zero", f"design value {parameter} = 0", case,
                                defaults={str(parameter): 0.0}))
    return found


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


def _properties(original, mutant: Mutant, draws: int, *, t_final=None, preset=None) -> tuple:
    case = mutant.case
    wanted = [p for p in original.properties if p != "omega_eps"]
    base = original.preset_values(preset).parameters if preset is not None else {}
    for draw in case_samples(original, draws, seed=0):
        parameters = {**draw.parameters, **base, **mutant.defaults}
        try:
            run = simulate(case.loop, t_final=t_final or case.horizons.check, dt=case.horizons.dt,
                           parameters=parameters, initial_state=draw.initial_state, compiled=False)
        except SimulationError as error:
            return "killed", f"a run blew up: {error}"
        run = held_to_sets(original, run, parameters)
        failed = [str(r) for r in check_case(original, run, properties=wanted).values() if not r.holds]
        if failed:
            return "killed", failed[0]
    return "survived", f"{draws} draws, every property held"


def _harsh(original, mutant: Mutant, draws: int) -> tuple:
    """A survivor's longer, harsher run: the law's full horizon, under each of its presets (the paper's
    tighter projection sets among them)."""
    for preset in (None, *original.presets):
        outcome, detail = _properties(original, mutant, draws, t_final=original.horizons.t_final, preset=preset)
        if outcome == "killed":
            where = f"preset {preset!r}" if preset else "the law's own values"
            return "killed", f"over {original.horizons.t_final:g} s with {where}: {detail}"
    return "survived", f"{original.horizons.t_final:g} s under every preset, every property held"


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
    if result.blow_ups:
        return "killed", f"{len(result.blow_ups)} of {samples} draws blew up"
    failed = [str(w.result) for w in result.worst.values() if not w.result.holds]
    return ("killed", failed[0]) if failed else ("survived", f"{samples} draws, every property held")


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
        if stages.get("inputs") == "killed":
            stages[stage], details[stage] = "skipped", "refused at the inputs"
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


def run_mutants(case, *, draws: int = 2, samples: int = 3, settings=None, every_stage: bool = True,
                select=None, progress=None) -> MutationReport:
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
        ``progress(outcome)`` after each mutant.
    """
    started = time.perf_counter()
    outcomes = []
    for mutant in mutants(case):
        if select is not None and not select(mutant):
            continue
        outcome = _run_one(case, mutant, draws=draws, samples=samples, settings=settings, every_stage=every_stage)
        outcomes.append(outcome)
        if progress is not None:
            progress(outcome)
    return MutationReport(case.name, tuple(outcomes), time.perf_counter() - started)
