"""Deciding a claim ``V' <= W``: premises, sympy, then z3 region by region, block by block, with cvc5
as a second opinion.

Notes
-----
The order of the provers, each sound on its own:

0. the premises: the claim's hypotheses and its symbols' sign assumptions must be satisfiable
   together (z3, with each one named); if they are not, the claim holds vacuously and the verdict
   is ``vacuous`` (never ``proved``), naming the smallest conflicting set;
1. sympy: the residual ``R = V' - W`` is identically zero or nonpositive by sign reasoning on
   the symbols' assumptions;
2. numeric falsification (hypothesis) looks for a candidate counterexample quickly;
3. the residual is split into regions where it is smooth (:mod:`dzsym.prove.regions`); on each,
   sympy's sign reasoning, then z3 on independent blocks of variables, then z3 on the whole
   region. z3 answers ``unsat`` (the region is proved), ``sat`` (a candidate) or ``unknown``
   (a timeout); on ``unknown`` cvc5 is asked (``ProverSettings(fallback=True)``), and with
   ``ProverSettings(certify=True)`` every region z3 proved is decided again by cvc5 from its own
   translation of the sympy expression: a disagreement makes the verdict unknown, with a note.

A candidate is rationalised and re-evaluated exactly in sympy against every hypothesis, sign
assumption (``integer`` included) and the original unsplit residual before the claim is called
refuted; a point where a denominator of the residual or of a hypothesis vanishes is never a
counterexample (the expression is undefined there). When a solver's model sits on such a point
the region is asked again with those denominators nonzero, up to ``ProverSettings.retries`` times.
A claim is proved only when every region is proved; after a proof the falsifier runs once more as
a cross-check, and a confirmed counterexample then would make the verdict unknown with a note.
An internal error on a claim is the verdict ``error`` with a one-line reason; a region split that
passes ``max_regions`` is ``unknown`` with the count.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp
import z3

from dzsym.derive.derivation import ERROR, PROVED, REFUTED, UNKNOWN, VACUOUS, Claim, Derivation
from dzsym.model.semantics import holds_for, sign_assumptions
from dzsym.prove.coordinates import ClaimFrame, claim_frame
from dzsym.prove.falsify import falsify
from dzsym.prove.regions import RegionExplosion, conjuncts, split_blocks, split_regions
from dzsym.prove.to_cvc5 import CVC5Printer
from dzsym.prove.to_z3 import Z3Printer, z3_rational
from dzsym.prove.verdict import Premises, RegionVerdict, Verdict

__all__ = ["prove_claim", "prove_derivation", "confirm_counterexample", "denominators", "ProverSettings",
           "premise_conflict"]


@dataclass(frozen=True, kw_only=True)
class ProverSettings:
    """Budgets and options of the provers.

    Parameters
    ----------
    query_timeout : float
        Seconds per solver query (z3 or cvc5).
    falsify_examples : int
        Examples the numeric falsifier draws.
    cross_check : bool
        Run the falsifier once more after a proof.
    certify : bool
        Decide again with cvc5 every region z3 proved; a disagreement makes the verdict unknown.
    fallback : bool
        Ask cvc5 where z3 answers unknown.
    max_regions : int
        The most regions the nonsmooth split may make before the claim is unknown.
    retries : int
        How often a region is asked again when a model sits where a denominator vanishes.
    coordinates : bool
        Look for a change of variables that makes the claim simpler (:mod:`dzsym.prove.coordinates`)
        when the derivation declares none.
    """

    query_timeout: float = 20.0
    falsify_examples: int = 150
    cross_check: bool = True
    certify: bool = False
    fallback: bool = True
    max_regions: int = 1024
    retries: int = 3
    coordinates: bool = True


def _positive(expr) -> bool:
    return bool(sp.sympify(expr).is_positive)


def _clear_positive_denominator(expr):
    """``num`` with ``expr = num/den`` and ``den > 0`` provably; else ``expr`` unchanged."""
    numerator, denominator = sp.fraction(sp.together(expr))
    if denominator != 1 and _positive(denominator):
        return sp.expand(numerator)
    return expr


def denominators(*exprs) -> set:
    """The bases of every negative integer power in ``exprs``: where one vanishes, the expression is undefined."""
    found = set()
    for expr in exprs:
        for node in sp.preorder_traversal(sp.sympify(expr)):
            if isinstance(node, sp.Pow) and node.exp.is_negative:
                found.add(node.base)
    return found


class _SolverContext:
    """One printer (z3 or cvc5) and its solvers; the sign assumptions of every symbol it has seen."""

    def __init__(self, printer, timeout, name):
        self.translate = printer
        self.backend = printer.backend
        self.name = name
        self.timeout_ms = max(1, int(timeout * 1000))
        self.proved_blocks: set = set()

    def solver(self, symbols=()):
        context = self.translate.context
        if any(s.is_integer for s in symbols):
            solver = self.backend.Solver(ctx=context)  # integrality leaves QF_NRA
        else:
            solver = self.backend.SolverFor("QF_NRA", ctx=context)
        if self.name == "z3":
            solver.set("timeout", self.timeout_ms)
        else:
            solver.set("tlimit-per", self.timeout_ms)
            solver.set("nl-cov", "true")  # cylindrical algebraic coverings: complete for QF_NRA
        return solver

    def check(self, facts, goal_positive=None, symbols=()):
        """``sat``/``unsat``/``unknown`` for facts (and ``goal > 0``), with the solver."""
        every = set(symbols)
        for fact in facts:
            every |= fact.free_symbols
        if goal_positive is not None:
            every |= sp.sympify(goal_positive).free_symbols
        solver = self.solver(every)
        for symbol in sorted(every, key=str):
            for fact in self.translate.assumption_constraints(symbol):
                solver.add(fact)
        for fact in facts:
            solver.add(self.translate(fact))
        if goal_positive is not None:
            solver.add(self.translate(goal_positive) > 0)
        answer = solver.check()
        return self._answer(answer), solver

    def _answer(self, answer):
        if answer == self.backend.unsat:
            return "unsat"
        if answer == self.backend.sat:
            return "sat"
        return "unknown"

    def reason(self, solver) -> str:
        try:
            return str(solver.reason_unknown())
        except Exception:  # noqa: BLE001 - cvc5's pythonic API raises its own SMTException when it cannot say
            return "unknown"

    def model_point(self, solver, symbols) -> dict | None:
        """Rational values of ``symbols`` in the solver's model (pinned near algebraic ones), or None."""
        model = solver.model()
        point, irrational = {}, []
        for symbol in sorted(symbols, key=str):
            value = model.eval(self.translate.variable(symbol), model_completion=True)
            fraction = _value_to_fraction(self.backend, value)
            if fraction is None:
                return None
            point[symbol] = fraction
            if not self.backend.is_rational_value(value):
                irrational.append(symbol)
        if not irrational or self.name != "z3":
            return point
        # Irrational (algebraic) values: pin each to a nearby short rational while z3 still agrees.
        for symbol in irrational:
            variable = self.translate.variable(symbol)
            for digits in (2, 4, 8, 16):
                candidate = Fraction(round(point[symbol] * 10**digits), 10**digits)
                solver.push()
                solver.add(variable == z3_rational(candidate))
                if solver.check() == z3.sat:
                    point[symbol] = candidate
                    break
                solver.pop()
        model = solver.model()
        return {s: _value_to_fraction(self.backend, model.eval(self.translate.variable(s), model_completion=True))
                for s in point}


def _value_to_fraction(backend, value) -> Fraction | None:
    if backend.is_rational_value(value):
        return Fraction(value.as_fraction())
    if backend is z3 and z3.is_algebraic_value(value):
        return Fraction(value.approx(30).as_fraction())
    return None


def _cvc5_context(timeout):
    return _SolverContext(CVC5Printer(), timeout, "cvc5")


def _exact_point(point: dict) -> dict:
    return {s: sp.Rational(v.numerator, v.denominator) if isinstance(v, Fraction) else sp.Rational(v)
            for s, v in point.items()}


def vanishing_denominators(exprs, point: dict) -> list:
    """The denominators of ``exprs`` that are zero at ``point``."""
    return _vanishing(denominators(*exprs), point)


def _vanishing(bases, point: dict) -> list:
    exact = _exact_point(point)
    return [d for d in sorted(bases, key=sp.default_sort_key) if d.free_symbols <= set(exact)
            and d.xreplace(exact) == 0]


def confirm_counterexample(residual, hypotheses, point: dict):
    """Re-evaluate exactly: every hypothesis and assumption holds and the residual is > 0.

    Every sign assumption of each symbol is checked (``positive``, ``nonnegative``, ``negative``,
    ``nonpositive``, ``nonzero``, ``zero``, ``integer``); a point where a denominator of the residual
    or of a hypothesis vanishes is rejected, the expression being undefined there.

    Returns the exact residual value, or ``None`` when the point is not a counterexample.
    """
    exact = _exact_point(point)
    for symbol, value in exact.items():
        if not all(holds_for(name, value) for name in sign_assumptions(symbol)):
            return None
    residual = sp.sympify(residual)
    hypotheses = [sp.sympify(h) for h in hypotheses]
    missing = (residual.free_symbols.union(*(h.free_symbols for h in hypotheses))) - set(exact)
    if missing:
        return None
    if vanishing_denominators([residual, *hypotheses], point):
        return None
    try:
        for hypothesis in hypotheses:
            if hypothesis.xreplace(exact) != sp.true:
                return None
        value = residual.xreplace(exact)
        if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            return None
        value = sp.nsimplify(value)
        if not (value.is_number and value.is_extended_real and value.is_finite and value > 0):
            return None
    except TypeError:  # a comparison with an undefined value
        return None
    return value


def _confirm_in_frame(frame: ClaimFrame, point: dict):
    """``point`` mapped back to the claim's own coordinates and re-evaluated on its original residual
    and hypotheses: ``(original point, exact residual value or None)``."""
    original = frame.original_point(point)
    return original, confirm_counterexample(frame.original_residual, frame.original_relations, original)


def _facts(derivation: Derivation, claim: Claim) -> tuple:
    return tuple(c for h in derivation.hypotheses_for(claim) for c in conjuncts(h.relation))


def premise_conflict(hypotheses, symbols, timeout=20.0, undecided: list | None = None) -> tuple | None:
    """The smallest set of named premises that contradict each other, or ``None`` if they can all hold.

    ``hypotheses`` are :class:`~dzsym.derive.derivation.Assumption` objects; the sign assumptions of
    ``symbols`` are premises too (named ``"x is positive"``). ``None`` also when z3 cannot decide;
    then a line saying so is appended to ``undecided`` (a list), if given.
    """
    printer = Z3Printer()
    named = []
    for symbol in sorted(symbols, key=str):
        for fact, name in zip(printer.assumption_constraints(symbol), sign_assumptions(symbol)):
            named.append((f"{symbol} is {name}", fact))
    for hypothesis in hypotheses:
        named.append((f"hypothesis {hypothesis.name!r}", printer(hypothesis.relation)))
    integer = any(s.is_integer for s in symbols)

    def answer(subset):
        solver = z3.Solver() if integer else z3.SolverFor("QF_NRA")
        solver.set("timeout", max(1, int(timeout * 1000)))
        solver.add(*[fact for _, fact in subset])
        return solver.check()

    def unsat(subset):
        return answer(subset) == z3.unsat

    first = answer(named)
    if first != z3.unsat:
        if first == z3.unknown and undecided is not None:
            undecided.append("z3 could not decide whether the premises can all hold")
        return None
    core = list(named)
    for item in list(core):  # deletion: what is left is a minimal conflicting set
        trial = [c for c in core if c is not item]
        if unsat(trial):
            core = trial
    return tuple(name for name, _ in core)


def _premises(derivation: Derivation, claim: Claim, symbols) -> Premises:
    rates = tuple((state, rate) for state, rate in derivation.dynamics.items())
    base = {h.name: h for h in derivation.hypotheses}
    return Premises(
        lyapunov=derivation.lyapunov,
        rates=rates,
        hypotheses=tuple(derivation.hypotheses_for(claim)),
        assumptions=tuple((str(s), sign_assumptions(s)) for s in sorted(symbols, key=str)),
        dropped=tuple(base[name] for name in claim.without if name in base),
        added=tuple(claim.extra),
        lhs_given=claim.lhs is not None,
    )


def _format_point(point) -> dict:
    return {str(s): str(sp.Rational(v.numerator, v.denominator)) if isinstance(v, Fraction) else str(v)
            for s, v in sorted(point.items(), key=lambda item: str(item[0]))}


@dataclass
class _RegionOutcome:
    verdict: str
    method: str
    blocks: int = 0
    point: dict | None = None
    value: object = None
    note: str = ""
    solver: str = ""


class _ClaimProver:
    """The state of one claim's decision: contexts, facts, the exact re-evaluation."""

    def __init__(self, settings, residual, relations, facts, symbols, frame: ClaimFrame | None = None):
        self.settings = settings
        self.residual, self.relations, self.facts, self.symbols = residual, relations, facts, symbols
        self.frame = frame or ClaimFrame(residual, tuple(relations), tuple(facts), residual, tuple(relations))
        self.z3 = _SolverContext(Z3Printer(), settings.query_timeout, "z3")
        self._cvc5 = None
        self.dens = denominators(residual, *relations)

    @property
    def cvc5(self):
        if self._cvc5 is None:
            self._cvc5 = _cvc5_context(self.settings.query_timeout)
        return self._cvc5

    def confirm(self, point):
        """``(point in the claim's own coordinates, exact residual there or None)``."""
        return _confirm_in_frame(self.frame, point)

    def _ask(self, context, local, residual):
        """Ask one solver with retries past vanishing denominators: an outcome."""
        extras = []
        for attempt in range(self.settings.retries + 1):
            answer, solver = context.check(local + tuple(extras), residual, symbols=self.symbols)
            where = " where denominators are nonzero" if extras else ""
            if answer == "unsat":
                return _RegionOutcome(PROVED, f"{context.name}{where}", solver=context.name)
            if answer == "unknown":
                return _RegionOutcome(UNKNOWN, f"{context.name} {context.reason(solver)}", solver=context.name)
            point = context.model_point(solver, self.symbols)
            if point is None:
                return _RegionOutcome(UNKNOWN, f"{context.name} model with irrational values", solver=context.name,
                                      note=f"{context.name} found a model that could not be read as rationals")
            original, value = self.confirm(point)
            if value is not None:
                return _RegionOutcome(REFUTED, f"{context.name} model", point=original, value=value,
                                      solver=context.name)
            vanishing = _vanishing(self.dens | denominators(residual), point)
            if not vanishing or attempt == self.settings.retries:
                reason = (f"on a vanishing denominator {', '.join(map(str, vanishing))} after {attempt} retries"
                          if vanishing else "that exact re-evaluation did not confirm")
                return _RegionOutcome(UNKNOWN, f"unconfirmed {context.name} model", solver=context.name,
                                      note=f"{context.name} found a point {reason}")
            extras += [sp.Ne(d, 0) for d in vanishing if sp.Ne(d, 0) not in extras]
        raise AssertionError("unreachable")

    def region(self, region) -> _RegionOutcome:
        residual = sp.expand(region.residual)
        if residual == 0:
            return _RegionOutcome(PROVED, "sympy (identically zero)")
        if residual.is_nonpositive:
            return _RegionOutcome(PROVED, "sympy (sign)")
        residual = _clear_positive_denominator(residual)
        local = tuple(self.facts) + tuple(c for cond in region.conditions for c in conjuncts(cond))
        blocks = split_blocks(residual, local)
        outcome = None
        if len(blocks) > 1 and self._blocks_proved(self.z3, blocks):
            outcome = _RegionOutcome(PROVED, "z3 (independent blocks)", len(blocks), solver="z3")
            if self.settings.certify:
                return self._certify_blocks(outcome, blocks, local, residual)
        if outcome is None:
            outcome = self._ask(self.z3, local, residual)
            outcome.blocks = len(blocks)
            if outcome.verdict == UNKNOWN and self.settings.fallback and outcome.point is None:
                second = self._ask(self.cvc5, local, residual)
                if second.verdict != UNKNOWN:
                    second.method = f"{second.method} (z3: {outcome.method})"
                    second.blocks = len(blocks)
                    return second
                outcome.note = "; ".join(n for n in (outcome.note, f"cvc5 fallback: {second.method}") if n)
        if outcome.verdict == PROVED and self.settings.certify:
            outcome = self._certify(outcome, local, residual)
        return outcome

    def _blocks_proved(self, context, blocks) -> bool:
        """Every block ``<= 0`` by ``context``'s solver (the region is then proved: a sum of such)."""
        for block in blocks:
            expression = _clear_positive_denominator(block.expression)
            if expression.is_nonpositive:
                continue
            # Regions repeat blocks (the observer block is the same under every projection switch).
            key = (sp.srepr(expression), frozenset(sp.srepr(f) for f in block.facts))
            if key in context.proved_blocks:
                continue
            answer, _ = context.check(block.facts, expression)
            if answer != "unsat":
                return False
            context.proved_blocks.add(key)
        return True

    def _certify_blocks(self, outcome, blocks, local, residual) -> _RegionOutcome:
        """cvc5 decides the same blocks (the split into blocks is sympy's, sound for either solver);
        failing that, the whole region."""
        if self._blocks_proved(self.cvc5, blocks):
            outcome.method += ", certified by cvc5"
            return outcome
        return self._certify(outcome, local, residual)

    def _certify(self, outcome, local, residual) -> _RegionOutcome:
        second = self._ask(self.cvc5, local, residual)
        if second.verdict == PROVED:
            outcome.method += ", certified by cvc5"
            return outcome
        if second.verdict == REFUTED:
            return _RegionOutcome(
                UNKNOWN, "z3 and cvc5 disagree", outcome.blocks, solver="z3+cvc5",
                note=(f"SOLVERS DISAGREE: z3 proved this region ({outcome.method}) but cvc5 found a counterexample "
                      f"confirmed exactly, {_format_point(second.point)}: a solver or translation bug"))
        outcome.method += f", not certified (cvc5: {second.method})"
        outcome.note = f"cvc5 could not certify this region: {second.method}"
        return outcome


def prove_claim(derivation: Derivation, claim: Claim | str, settings: ProverSettings | None = None) -> Verdict:
    """Decide one claim of a derivation; see the module notes for the method.

    Never raises for a failure of the provers on the claim: that is the verdict ``error`` with a
    one-line reason in ``note``. A claim id the derivation does not have raises
    :class:`~dzsym.errors.DerivationError`.
    """
    settings = settings or ProverSettings()
    claim = derivation.claim(claim) if isinstance(claim, str) else claim
    started = time.perf_counter()
    state = {}
    try:
        return _prove(derivation, claim, settings, started, state)
    except Exception as error:  # no crash loses a claim: report it and let the others go on
        reason = " ".join(f"{type(error).__name__}: {error}".split())
        return _verdict(derivation, claim, started, state, ERROR, "internal error", note=reason)


def _verdict(derivation, claim, started, state, kind, method, regions=(), point=None, value=None, note="",
             extras=None):
    hypotheses = derivation.hypotheses_for(claim)
    extras = dict(extras or {})
    if "coordinates" in state:  # decided after a change of variables: say which
        method = f"{method}; in coordinates {state['coordinates']}"
        extras["coordinates"] = state["coordinates"]
    return Verdict(
        derivation=derivation.name, claim_id=claim.id, statement=claim.statement, verdict=kind,
        method=method, seconds=time.perf_counter() - started, expected=claim.expect,
        lhs=state.get("lhs", sp.nan), bound=claim.bound, residual=state.get("residual", sp.nan),
        hypotheses=tuple(h.name for h in hypotheses), regions=tuple(regions),
        counterexample=None if point is None else _format_point(point),
        residual_value=None if value is None else str(value), note=note, premises=state.get("premises"),
        extras=extras,
    )


def _prove(derivation, claim, settings, started, state) -> Verdict:
    hypotheses = derivation.hypotheses_for(claim)
    relations = [h.relation for h in hypotheses]
    facts = _facts(derivation, claim)
    lhs = derivation.lhs(claim)
    residual = lhs - claim.bound
    symbols = residual.free_symbols.union(*(r.free_symbols for r in relations))
    state.update(lhs=lhs, residual=residual)
    state["premises"] = _premises(derivation, claim, symbols)

    def verdict(*args, **kw):
        return _verdict(derivation, claim, started, state, *args, **kw)

    premise_notes: list = []
    conflict = premise_conflict(hypotheses, symbols, settings.query_timeout, premise_notes)
    if conflict is not None:
        return verdict(VACUOUS, "z3 (the premises are unsatisfiable)",
                       note=f"the premises contradict each other, so the claim holds vacuously: {'; '.join(conflict)}")

    # Decided in the derivation's proof coordinates or ones found for the claim; reported in its own.
    frame = claim_frame(residual, relations, facts, declared=derivation.change_of_coordinates(),
                        find=settings.coordinates)
    residual, relations, facts, symbols = frame.residual, list(frame.relations), frame.facts, frame.symbols
    if frame.change is not None:
        state["coordinates"] = frame.describe()

    expanded = sp.expand(residual)
    if expanded == 0 or expanded.is_nonpositive:
        return verdict(PROVED, "sympy (sign reasoning on the whole residual)",
                       note="; ".join(f"{n}: the proof may be vacuous" for n in premise_notes))

    def numeric_candidate():
        found = falsify(residual, relations, max_examples=settings.falsify_examples)
        if found is None:
            return None, None
        point, value = _confirm_in_frame(frame, {s: Fraction(v) for s, v in found.items()})
        return (point, value) if value is not None else (None, None)

    if claim.expect == REFUTED:
        point, value = numeric_candidate()
        if point is not None:
            return verdict(REFUTED, "numeric falsification (hypothesis), confirmed exactly", point=point, value=value)

    prover = _ClaimProver(settings, residual, relations, facts, symbols, frame)

    def feasible(conditions):
        answer, _ = prover.z3.check([c for cond in conditions for c in conjuncts(cond)])
        return answer != "unsat"

    try:
        regions = split_regions(residual, feasible=feasible, max_regions=settings.max_regions)
    except RegionExplosion as explosion:
        return verdict(UNKNOWN, f"region split stopped at {explosion.count} regions", note=str(explosion))
    records, unknown, notes = [], [], []
    for index, region in enumerate(regions, 1):
        tick = time.perf_counter()
        outcome = prover.region(region)
        records.append(RegionVerdict(region.label, outcome.verdict, outcome.method, time.perf_counter() - tick,
                                     outcome.blocks))
        if outcome.note:
            (notes if outcome.verdict != UNKNOWN else unknown).append(f"region '{region.label}': {outcome.note}")
        if outcome.verdict == REFUTED:
            return verdict(REFUTED, f"{outcome.method} on region {index}/{len(regions)}, confirmed exactly",
                           records, outcome.point, outcome.value)
        if outcome.verdict == UNKNOWN and not outcome.note:
            unknown.append(f"region '{region.label}': {outcome.method}")
    extras = {"certified": settings.certify and all("certified by cvc5" in r.method or r.method.startswith("sympy")
                                                   or r.method.startswith("cvc5") for r in records)}
    if unknown:
        return verdict(UNKNOWN, f"{len(regions)} region(s), {len(unknown)} undecided", records,
                       note="; ".join(unknown + notes), extras=extras)
    methods = sorted({r.method for r in records})
    method = f"{len(regions)} region{'s' if len(regions) != 1 else ''}: " + ", ".join(
        f"{m} x{sum(1 for r in records if r.method == m)}" for m in methods)
    if settings.cross_check:
        point, value = numeric_candidate()
        if point is not None:
            return verdict(UNKNOWN, method, records, point, value,
                           note="the falsifier found a confirmed counterexample to a proved claim: prover bug")
    notes += [f"{n}: the proof may be vacuous" for n in premise_notes]
    return verdict(PROVED, method, records, note="; ".join(notes), extras=extras)


def prove_derivation(derivation: Derivation, settings: ProverSettings | None = None) -> list:
    """Every claim of one derivation."""
    return [prove_claim(derivation, claim, settings) for claim in derivation.claims]


