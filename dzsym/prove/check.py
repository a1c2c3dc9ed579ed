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

import functools
import hashlib
import math
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction

import sympy as sp
import z3

from dzsym import interrupts
from dzsym.derive.derivation import ERROR, PROVED, REFUTED, UNKNOWN, VACUOUS, Assumption, Claim, Derivation
from dzsym.errors import ModelError
from dzsym.model.semantics import holds_for, sign_assumptions
from dzsym.model.smooth import Abstraction, abstract, smooth_applications
from dzsym.prove.coordinates import ClaimFrame, claim_frame
from dzsym.prove.deadline import DeadlineMissed, within_deadline
from dzsym.prove.enclosure import decide_on_boxes, point_decides, point_enclosure, premise_box, show
from dzsym.prove.falsify import falsify
from dzsym.prove.regions import RegionExplosion, conjuncts, split_blocks, split_regions
from dzsym.prove.to_cvc5 import CVC5Printer
from dzsym.prove.to_z3 import Z3Printer
from dzsym.prove.verdict import Premises, RegionVerdict, Verdict

__all__ = [
    "MAX_QUERY_TIMEOUT",
    "ClaimDecision",
    "ProverSettings",
    "RegionResult",
    "confirm_counterexample",
    "denominators",
    "premise_conflict",
    "prove_claim",
    "prove_derivation",
]


# z3 puts its own SIGINT handler in place during every query and answers "unknown (interrupted from
# keyboard)": a Ctrl-C would become an unknown verdict and the run would go on. Off, Ctrl-C is Python's
# (dzsym.interrupts), acted on when the query returns, within its timeout.
z3.set_param("ctrl_c", False)

#: The longest solver query, in seconds: z3 takes its timeout in milliseconds as a 32-bit unsigned
#: integer (at most 4,294,967 s), and the cvc5 fallback's wall-clock deadline is twice the query's plus
#: 5 s; 10**6 s (11.6 days) keeps both inside.
MAX_QUERY_TIMEOUT = 1e6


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
    box_seconds, max_boxes : float, int
        The budget of the branch-and-bound on enclosures (:mod:`dzsym.prove.enclosure`) that decides a
        claim with smooth functions the facts leave undecided.
    smooth_facts : dict, optional
        The table of facts about smooth functions (:data:`dzsym.model.smooth.FACTS` when ``None``); a
        test injects a wrong one to show the facts matter.
    """

    query_timeout: float = 20.0
    falsify_examples: int = 150
    cross_check: bool = True
    certify: bool = False
    fallback: bool = True
    max_regions: int = 1024
    retries: int = 3
    coordinates: bool = True
    box_seconds: float = 20.0
    max_boxes: int = 4000
    smooth_facts: dict | None = None

    def __post_init__(self):
        timeout = self.query_timeout
        if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not (
                math.isfinite(timeout) and 0 < timeout <= MAX_QUERY_TIMEOUT):
            raise ModelError(f"query_timeout={timeout!r} must be a number of seconds in (0, {MAX_QUERY_TIMEOUT:g}]")
        seconds = self.box_seconds
        if isinstance(seconds, bool) or not isinstance(seconds, int | float) or not (math.isfinite(seconds)
                                                                                      and seconds > 0):
            raise ModelError(f"box_seconds={seconds!r} must be a positive number of seconds")
        if isinstance(self.max_boxes, bool) or not isinstance(self.max_boxes, int) or self.max_boxes < 1:
            raise ModelError(f"max_boxes={self.max_boxes!r} must be a positive integer")


def _positive(expr) -> bool:
    return bool(sp.sympify(expr).is_positive)


def _without_denominator(expr) -> bool:
    """No part of ``expr`` can be a denominator: powers are positive integers, numbers are integers or floats."""
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Pow) and not (node.exp.is_Integer and node.exp > 0):
            return False
        if isinstance(node, (sp.exp, sp.Rational)) and not isinstance(node, sp.Integer):
            return False
    return True


def _number_denominators(expr) -> int | None:
    """The least common multiple of the terms' denominators when each is a number (rational coefficients), else None."""
    scale = 1
    for term in sp.Add.make_args(expr):
        denominator = sp.fraction(term)[1]
        if not denominator.is_Integer:
            return None
        scale = math.lcm(scale, abs(int(denominator)))
    return scale


def _clear_positive_denominator(expr):
    """``num`` with ``expr = num/den`` and ``den > 0`` provably; else ``expr`` unchanged."""
    if _without_denominator(expr):  # ``together`` would find the denominator 1, at a cost (most blocks)
        return expr
    scale = _number_denominators(expr)
    if scale is not None:  # what ``together`` gives for rational coefficients, 5-7 times faster on T1, T2
        return sp.expand(expr * scale) if scale != 1 else expr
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
        self._terms: dict = {}

    def term(self, fact):
        """``fact`` translated, once per context (region conditions repeat in every feasibility check)."""
        if fact not in self._terms:
            self._terms[fact] = self.translate(fact)
        return self._terms[fact]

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
            solver.add(self.term(fact))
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
                solver.add(variable == self.translate.number(candidate))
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
    if smooth_applications(residual, *hypotheses):
        return _confirm_by_enclosure(residual, hypotheses, exact)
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


def _confirm_by_enclosure(residual, hypotheses, exact: dict):
    """With smooth functions the values are not rational: each hypothesis must hold on its arb enclosure
    at the point (128 bits) and the residual's enclosure must be ``> 0``. Returns the residual's exact
    value there (a sympy number, such as ``1/2 - sin(1/2)``) or ``None``."""
    for hypothesis in hypotheses:
        if point_decides(hypothesis, exact) is not True:
            return None
    ball = point_enclosure(residual, exact)
    if not (ball.is_finite() and ball > 0):
        return None
    return _SmoothValue(residual.xreplace(exact), show(ball))


class _SmoothValue:
    """An exact value with no rational form, shown with its enclosure: ``1/2 - sin(1/2) in [0.02, 0.03]``."""

    def __init__(self, value, enclosure: str):
        self.value, self.enclosure = value, enclosure

    def __str__(self):
        return f"{self.value} in {self.enclosure}"


def _confirm_in_frame(frame: ClaimFrame, point: dict):
    """``point`` mapped back to the claim's own coordinates and re-evaluated on its original residual
    and hypotheses: ``(original point, exact residual value or None)``."""
    original = frame.original_point(point)
    # The claim's own variables only: an abstraction variable's model value ([sin(x1)] = -7/8) is no part of it.
    original = {s: v for s, v in original.items() if s in frame.original_symbols}
    return original, confirm_counterexample(frame.original_residual, frame.original_relations, original)


def _facts(derivation: Derivation, claim: Claim) -> tuple:
    return tuple(c for h in derivation.hypotheses_for(claim) for c in conjuncts(h.relation))


def premise_conflict(hypotheses, symbols, timeout=20.0, undecided: list | None = None, *,
                     minimal: bool = True) -> tuple | None:
    """The smallest set of named premises that contradict each other, or ``None`` if they can all hold.

    ``minimal=False`` skips the search for the smallest set (one query): every premise is returned.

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
    if not minimal:
        return tuple(name for name, _ in core)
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


def block_key(solver: str, expression, facts) -> str:
    """A digest of one block's question to one solver: equal digests, the same solver asked the same query
    (the expression and facts printed with every symbol's assumptions), so one ``unsat`` answers both."""
    text = "\n".join([solver, sp.srepr(expression), *sorted(_printed(f) for f in facts)])
    return hashlib.sha256(text.encode()).hexdigest()


@functools.lru_cache(maxsize=8192)
def _printed(fact) -> str:
    """``sp.srepr(fact)``, remembered: a claim's blocks share most of their facts, and printing them for every
    block's key was a tenth of theorem 2's decision. Keyed on the fact itself, whose equality is sympy's
    structural one, symbols' assumptions included, so two facts printed alike are the same fact."""
    return sp.srepr(fact)


class _ClaimProver:
    """The state of one claim's decision: contexts, facts, the exact re-evaluation.

    Blocks are asked in z3's main context, where only an ``unsat`` is kept (a proof does not depend
    on what else the process asked before). A whole region, whose model may become the reported
    counterexample, is asked in a z3 context of its own, and so in a cvc5 context of its own unless
    one is passed: z3's and cvc5's models (and cvc5's success) depend on the terms their context has
    met, and a fresh context makes them the same whichever process asks, after whatever.
    ``proved_blocks`` holds the :func:`block_key` of every block proved so far, shared with whoever
    passes the same set.
    """

    def __init__(self, settings, residual, relations, facts, symbols, proved_blocks=None, cvc5=None,
                 frame: ClaimFrame | None = None):
        self.settings = settings
        self.residual, self.relations, self.facts, self.symbols = residual, relations, facts, symbols
        self.frame = frame or ClaimFrame(residual, tuple(relations), tuple(facts), residual, tuple(relations))
        self.z3 = _SolverContext(Z3Printer(), settings.query_timeout, "z3")
        self._z3_alone = None
        self._cvc5 = cvc5
        self.dens = denominators(residual, *relations)
        self.proved_blocks = set() if proved_blocks is None else proved_blocks

    @property
    def z3_alone(self):
        """z3 in a context of its own (creating one costs ~10 ms: only for a whole region)."""
        if self._z3_alone is None:
            self._z3_alone = _SolverContext(Z3Printer(context=z3.Context()), self.settings.query_timeout, "z3")
        return self._z3_alone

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
                          if vanishing else "that re-evaluation on the claim as written did not confirm")
                return _RegionOutcome(UNKNOWN, f"unconfirmed {context.name} model", solver=context.name,
                                      note=f"{context.name} found a point {reason}")
            extras += [sp.Ne(d, 0) for d in vanishing if sp.Ne(d, 0) not in extras]
        raise AssertionError("unreachable")

    def _ask_within_deadline(self, context, local, residual) -> _RegionOutcome:
        """:meth:`_ask` in a child killed at twice the query timeout plus 5 s of wall clock
        (:mod:`dzsym.prove.deadline`: cvc5's own limit can slip by minutes); past it, ``unknown``. Twice
        leaves room for one retry past a vanishing denominator, which is rare (the first answer is
        almost always final)."""
        seconds = 2 * self.settings.query_timeout + 5.0
        try:
            return within_deadline(lambda: self._ask(context, local, residual), seconds)
        except DeadlineMissed:
            return _RegionOutcome(UNKNOWN, f"{context.name} past its {self.settings.query_timeout:g} s limit, "
                                  f"ended at {seconds:g} s", solver=context.name)
        except RuntimeError as error:
            return _RegionOutcome(UNKNOWN, f"{context.name} failed: {error}", solver=context.name)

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
            outcome = self._ask(self.z3_alone, local, residual)
            outcome.blocks = len(blocks)
            if outcome.verdict == UNKNOWN and self.settings.fallback and outcome.point is None:
                second = self._ask_within_deadline(self.cvc5, local, residual)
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
            key = block_key(context.name, expression, block.facts)
            if key in self.proved_blocks:
                continue
            answer, _ = context.check(block.facts, expression)
            if answer != "unsat":
                return False
            self.proved_blocks.add(key)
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


def prove_claim(derivation: Derivation, claim: Claim | str, settings: ProverSettings | None = None, *,
                proved_blocks: set | None = None) -> Verdict:
    """Decide one claim of a derivation; see the module notes for the method.

    The regions are decided one after the other here (:class:`ClaimDecision` for deciding them
    elsewhere); ``proved_blocks`` is a set of :func:`block_key` digests to share between claims.
    Never raises for a failure of the provers on the claim: that is the verdict ``error`` with a
    one-line reason in ``note``. A claim id the derivation does not have raises
    :class:`~dzsym.errors.DerivationError`.
    """
    settings = settings or ProverSettings()
    claim = derivation.claim(claim) if isinstance(claim, str) else claim
    decision = ClaimDecision(derivation, claim, settings)
    proved_blocks = set() if proved_blocks is None else proved_blocks
    interrupts_before = interrupts.received()
    try:
        decision.prepare()
        if decision.final is not None:
            return decision.final
        results = []
        for index in range(len(decision.regions)):
            results.append(decision.decide_region(index, proved_blocks))
            if results[-1].outcome.verdict == REFUTED:
                break
        return decision.conclude(results)
    except Exception as error:  # no crash loses a claim: report it and let the others go on
        interrupts.raise_if_interrupted(error, since=interrupts_before)
        return decision.failed(" ".join(f"{type(error).__name__}: {error}".split()))


def _facts_record(abstraction: Abstraction) -> list:
    """The facts introduced for a claim's smooth applications, as plain data for the verdict record."""
    return [{"name": f.name, "statement": f.statement, "source": f.source, "application": str(f.application),
             "relation": str(f.relation)} for f in abstraction.facts]


def prove_inequality(name: str, source: str, lhs, bound, hypotheses, settings: ProverSettings | None = None) -> Verdict:
    """Decide ``lhs <= bound`` under ``hypotheses`` (Assumptions) for every value of every symbol, as a claim.

    A side condition of a proof (a chain's composition, a completed square's maximum) has no
    dynamics: it is decided as the claim ``lhs <= bound`` of a derivation whose one state (a fresh
    placeholder, its own candidate) appears nowhere in it, with every symbol a signal.
    """
    symbols = set(sp.sympify(lhs).free_symbols | sp.sympify(bound).free_symbols)
    for hypothesis in hypotheses:
        symbols |= sp.sympify(hypothesis.relation).free_symbols
    taken = {str(s) for s in symbols}
    placeholder = "placeholder"
    while placeholder in taken:
        placeholder += "_"
    state = sp.Symbol(placeholder, real=True)
    derivation = Derivation(name=name, title=name, source=source or name, dynamics={state: sp.Integer(0)},
                            lyapunov=state, signals=tuple(sorted(symbols, key=str)), hypotheses=tuple(hypotheses),
                            claims=(Claim(name, bound, lhs=lhs),))
    return prove_claim(derivation, derivation.claims[0], settings)


def _verdict(derivation, claim, seconds, state, kind, method, regions=(), point=None, value=None, note="",
             extras=None):
    hypotheses = derivation.hypotheses_for(claim)
    extras = dict(extras or {})
    if "coordinates" in state:  # decided after a change of variables: say which
        method = f"{method}; in coordinates {state['coordinates']}"
        extras["coordinates"] = state["coordinates"]
    return Verdict(
        derivation=derivation.name, claim_id=claim.id, statement=claim.statement, verdict=kind,
        method=method, seconds=seconds, expected=claim.expect,
        lhs=state.get("lhs", sp.nan), bound=claim.bound, residual=state.get("residual", sp.nan),
        hypotheses=tuple(h.name for h in hypotheses), regions=tuple(regions),
        counterexample=None if point is None else _format_point(point),
        residual_value=None if value is None else str(value), note=note, premises=state.get("premises"),
        extras=extras,
    )


#: Whether a region's conditions can hold, by the conditions (sympy objects: with their symbols' assumptions)
#: and the timeout: claims with one switching structure (theorem 1 and its findings) ask the same ones.
_FEASIBLE: dict = {}
_FEASIBLE_LIMIT = 4096


@dataclass(frozen=True)
class RegionResult:
    """What deciding one region gave: its outcome, the seconds it took, the blocks it proved (their keys)."""

    index: int
    outcome: _RegionOutcome
    seconds: float
    proved_blocks: frozenset = frozenset()


@dataclass(frozen=True)
class CrossCheck:
    """The falsifier's run after a proof: a confirmed point (or ``None``) and the seconds it took."""

    point: dict | None
    value: object
    seconds: float


@dataclass
class ClaimDecision:
    """One claim's decision in stages, so that its regions can be decided in any process, in any order.

    :meth:`prepare` runs the premises, sympy, the numeric first pass of an expected refutation and
    the region split: :attr:`final` is then the verdict when the claim was decided there, else
    :attr:`regions` is what is left. :meth:`decide_region` decides one region on its own (its own
    z3 context), :meth:`cross_check` runs the falsifier after a proof, and :meth:`conclude` reads the
    regions' results in region order, stopping at the first refuted one as a serial decision would:
    the verdict, its regions and its counterexample do not depend on who decided which region when.
    The object pickles (without its solver state), for a worker process; ``seconds`` is the time its
    stages took, wherever they ran.

    Under ``settings.certify`` the regions share one cvc5 context, as they did when regions were
    only decided in series: cvc5's answers depend on the terms its context has met (8 of theorem 1's
    33 regions are certified only after earlier regions), so such a claim's regions must be decided
    in one process, in order, for its verdict not to depend on the schedule
    (:mod:`dzsym.prove.parallel` does so).
    """

    derivation: Derivation
    claim: Claim
    settings: ProverSettings
    final: Verdict | None = None
    regions: tuple = ()
    seconds: float = 0.0
    state: dict = field(default_factory=dict)
    premise_notes: list = field(default_factory=list)
    _cvc5: object = field(default=None, repr=False, compare=False)

    def __getstate__(self):
        return {**self.__dict__, "_cvc5": None}  # solver terms do not pickle

    def _verdict(self, *args, **kw) -> Verdict:
        abstraction = self.state.get("smooth")
        if abstraction is not None:  # every fact the provers were given is listed in the verdict
            kw["extras"] = {**dict(kw.get("extras") or {}), "facts": _facts_record(abstraction),
                            "abstraction": {str(v): str(a) for v, a in zip(abstraction.variables,
                                                                           abstraction.applications)}}
        return _verdict(self.derivation, self.claim, self.seconds, self.state, *args, **kw)

    def _on_boxes(self, records, undecided, extras) -> Verdict:
        """The branch and bound on enclosures over the box the premises bound, for a claim with smooth
        functions whose facts left regions undecided (:mod:`dzsym.prove.enclosure`)."""
        abstraction: Abstraction = self.state["smooth"]
        residual, relations = self.state["residual"], list(self.state["relations"])
        domains = [abstraction.restore(f.relation) for f in abstraction.facts if f.name.startswith("domain")]
        symbols = residual.free_symbols.union(*(r.free_symbols for r in relations))
        box, unbounded = premise_box(symbols, relations + domains)
        facts_note = "; ".join(undecided)
        if unbounded:
            return self._verdict(UNKNOWN, "facts undecided; no box for the enclosures", records,
                                 note=f"{facts_note}; the branch and bound on enclosures needs a numeric bound on "
                                 f"{', '.join(sorted(map(str, unbounded)))} in the hypotheses", extras=extras)
        decision = decide_on_boxes(residual, relations + domains, box, seconds=self.settings.box_seconds,
                                   max_boxes=self.settings.max_boxes)
        self.seconds += decision.seconds
        extras = {**extras, "boxes": decision.as_dict(), "certified": False}
        method = f"branch and bound on arb enclosures, {decision.summary()}"
        if decision.verdict == PROVED:
            return self._verdict(PROVED, method, records, note=f"the facts left undecided: {facts_note}",
                                 extras=extras)
        if decision.verdict == REFUTED:
            value = confirm_counterexample(residual, relations, decision.point)
            if value is not None:
                return self._verdict(REFUTED, f"{method}, confirmed by enclosure", records, decision.point, value,
                                     extras=extras)
        unresolved = "; ".join(", ".join(f"{k} in [{lo}, {hi}]" for k, (lo, hi) in b.bounds.items())
                               for b in decision.unresolved[:3])
        return self._verdict(UNKNOWN, method, records, extras=extras,
                             note=f"{facts_note}; {decision.reason}" + (f"; e.g. {unresolved}" if unresolved else ""))

    def failed(self, reason: str) -> Verdict:
        """The verdict ``error`` with ``reason``."""
        return self._verdict(ERROR, "internal error", note=reason)

    def _inputs(self):
        """The claim as decided: in the frame's coordinates once :meth:`prepare` has chosen them."""
        frame = self.state.get("frame")
        if frame is not None:
            return frame.residual, list(frame.relations), frame.facts, frame.symbols
        return (self.state["residual"], self.state["relations"], self.state["facts"], self.state["symbols"])

    def prepare(self) -> None:
        started = time.perf_counter()
        try:
            self._prepare()
        finally:
            self.seconds += time.perf_counter() - started
        if self.final is not None:  # its seconds were read before the stage ended
            self.final = replace(self.final, seconds=self.seconds)

    def _prepare(self) -> None:
        derivation, claim, settings, state = self.derivation, self.claim, self.settings, self.state
        hypotheses = derivation.hypotheses_for(claim)
        relations = [h.relation for h in hypotheses]
        facts = _facts(derivation, claim)
        lhs = derivation.lhs(claim)
        residual = lhs - claim.bound
        symbols = residual.free_symbols.union(*(r.free_symbols for r in relations))
        state.update(lhs=lhs, residual=residual, relations=relations, facts=facts, symbols=symbols)
        state["premises"] = _premises(derivation, claim, symbols)
        verdict = self._verdict

        true_residual, true_relations = residual, list(relations)
        abstraction = None
        if smooth_applications(residual, *relations):
            # Each smooth application becomes a variable with its facts (dzsym.model.smooth); the claim as
            # written stays in state for confirming counterexamples and for the branch and bound.
            abstraction = abstract(residual, *relations, facts_table=settings.smooth_facts)
            state["smooth"] = abstraction
            residual, *relations = abstraction.expressions
            hypotheses = [Assumption(h.name, r, h.statement) for h, r in zip(hypotheses, relations)]
            hypotheses += [Assumption(f.name, f.relation, f.statement) for f in abstraction.facts]
            relations = [h.relation for h in hypotheses]
            facts = tuple(c for r in relations for c in conjuncts(r))
            symbols = residual.free_symbols.union(*(r.free_symbols for r in relations))

        conflict = premise_conflict(hypotheses, symbols, settings.query_timeout, self.premise_notes)
        if conflict is not None:
            self.final = verdict(VACUOUS, "z3 (the premises are unsatisfiable)",
                                 note="the premises contradict each other, so the claim holds vacuously: "
                                 f"{'; '.join(conflict)}")
            return

        # Decided in the derivation's proof coordinates or ones found for the claim; reported in its own.
        # With smooth functions no change is searched for (its variables would mix the abstractions').
        frame = claim_frame(residual, relations, facts, declared=derivation.change_of_coordinates(),
                            find=settings.coordinates and abstraction is None)
        if abstraction is not None:
            frame = replace(frame, original_residual=true_residual, original_relations=tuple(true_relations))
        state["frame"] = frame
        residual, relations, facts, symbols = frame.residual, list(frame.relations), frame.facts, frame.symbols
        if frame.change is not None:
            state["coordinates"] = frame.describe()

        expanded = sp.expand(residual)
        if expanded == 0 or expanded.is_nonpositive:
            self.final = verdict(PROVED, "sympy (sign reasoning on the whole residual)",
                                 note="; ".join(f"{n}: the proof may be vacuous" for n in self.premise_notes))
            return

        if claim.expect == REFUTED:
            point, value = self._numeric_candidate()
            if point is not None:
                how = "by enclosure" if "smooth" in state else "exactly"
                self.final = verdict(REFUTED, f"numeric falsification (hypothesis), confirmed {how}",
                                     point=point, value=value)
                return

        prover = _ClaimProver(settings, residual, relations, facts, symbols, frame=frame)

        def feasible(conditions):
            facts = tuple(c for cond in conditions for c in conjuncts(cond))
            key = (facts, prover.z3.timeout_ms)
            if key not in _FEASIBLE:
                if len(_FEASIBLE) >= _FEASIBLE_LIMIT:
                    _FEASIBLE.clear()
                _FEASIBLE[key] = prover.z3.check(list(facts))[0] != "unsat"
            return _FEASIBLE[key]

        try:
            self.regions = tuple(split_regions(residual, feasible=feasible, max_regions=settings.max_regions))
        except RegionExplosion as explosion:
            self.final = verdict(UNKNOWN, f"region split stopped at {explosion.count} regions", note=str(explosion))

    def _numeric_candidate(self):
        residual, relations, _, _ = self._inputs()
        if "smooth" in self.state:  # the real functions, not their abstraction, are sampled
            residual, relations = self.state["residual"], self.state["relations"]
            found = falsify(residual, relations, max_examples=self.settings.falsify_examples)
            if found is None:
                return None, None
            point = {s: Fraction(v) for s, v in found.items()}
            value = confirm_counterexample(residual, relations, point)
            return (point, value) if value is not None else (None, None)
        found = falsify(residual, relations, max_examples=self.settings.falsify_examples)
        if found is None:
            return None, None
        frame = self.state.get("frame") or ClaimFrame(residual, tuple(relations), (), residual, tuple(relations))
        point, value = _confirm_in_frame(frame, {s: Fraction(v) for s, v in found.items()})
        return (point, value) if value is not None else (None, None)

    def decide_region(self, index: int, proved_blocks: set) -> RegionResult:
        """Decide region ``index``; the keys of the blocks it proves are added to ``proved_blocks`` too."""
        started = time.perf_counter()
        before = set(proved_blocks)
        if self.settings.certify and self._cvc5 is None:
            self._cvc5 = _cvc5_context(self.settings.query_timeout)
        prover = _ClaimProver(self.settings, *self._inputs(), proved_blocks=proved_blocks, cvc5=self._cvc5,
                              frame=self.state.get("frame"))
        outcome = prover.region(self.regions[index])
        return RegionResult(index, outcome, time.perf_counter() - started, frozenset(proved_blocks - before))

    def cross_check(self) -> CrossCheck:
        started = time.perf_counter()
        point, value = self._numeric_candidate()
        return CrossCheck(point, value, time.perf_counter() - started)

    def conclude(self, results, cross_check: CrossCheck | None = None) -> Verdict:
        """The verdict from the regions' results (any order; none after the first refuted region is needed).

        A refuted region's counterexample is re-evaluated here, on the original residual, before it is
        reported. ``cross_check`` is the falsifier's run if it was made elsewhere; it is run here otherwise
        (only when every region was proved and ``settings.cross_check``).
        """
        started = time.perf_counter()
        try:
            return self._conclude(sorted(results, key=lambda r: r.index), cross_check)
        finally:
            self.seconds += time.perf_counter() - started

    def _conclude(self, results, cross) -> Verdict:
        # Counterexamples come back in the claim's own coordinates: confirmed on the claim as written.
        residual, relations = self.state["residual"], self.state["relations"]
        regions, settings = self.regions, self.settings
        records, unknown, notes = [], [], []
        for expected, result in enumerate(results):
            if result.index != expected:
                raise ValueError(f"region {expected + 1}/{len(regions)} has no result")
            self.seconds += result.seconds
            outcome, region = result.outcome, regions[result.index]
            value = None
            if outcome.verdict == REFUTED:  # again here: the region may have been decided in another process
                value = confirm_counterexample(residual, relations, outcome.point)
                if value is None:
                    outcome = _RegionOutcome(UNKNOWN, f"unconfirmed {outcome.method}", outcome.blocks,
                                             note="its counterexample did not confirm on the original residual")
            records.append(RegionVerdict(region.label, outcome.verdict, outcome.method, result.seconds,
                                         outcome.blocks))
            if outcome.note:
                (notes if outcome.verdict != UNKNOWN else unknown).append(f"region '{region.label}': {outcome.note}")
            if outcome.verdict == REFUTED:
                how = "by enclosure" if "smooth" in self.state else "exactly"
                return self._verdict(REFUTED, f"{outcome.method} on region {result.index + 1}/{len(regions)}, "
                                     f"confirmed {how}", records, outcome.point, value)
            if outcome.verdict == UNKNOWN and not outcome.note:
                unknown.append(f"region '{region.label}': {outcome.method}")
        if len(results) != len(regions):
            raise ValueError(f"{len(results)} results for {len(regions)} regions, none refuted")
        extras = {"certified": settings.certify and all("certified by cvc5" in r.method or r.method.startswith("sympy")
                                                       or r.method.startswith("cvc5") for r in records)}
        if unknown and "smooth" in self.state:
            return self._on_boxes(records, unknown + notes, extras)
        if unknown:
            return self._verdict(UNKNOWN, f"{len(regions)} region(s), {len(unknown)} undecided", records,
                                 note="; ".join(unknown + notes), extras=extras)
        methods = sorted({r.method for r in records})
        method = f"{len(regions)} region{'s' if len(regions) != 1 else ''}: " + ", ".join(
            f"{m} x{sum(1 for r in records if r.method == m)}" for m in methods)
        if settings.cross_check:
            cross = cross or self.cross_check()
            self.seconds += cross.seconds
            value = None if cross.point is None else confirm_counterexample(residual, relations, cross.point)
            if value is not None:
                return self._verdict(UNKNOWN, method, records, cross.point, value,
                                     note="the falsifier found a confirmed counterexample to a proved claim: prover bug")
        notes += [f"{n}: the proof may be vacuous" for n in self.premise_notes]
        return self._verdict(PROVED, method, records, note="; ".join(notes), extras=extras)


def prove_derivation(derivation: Derivation, settings: ProverSettings | None = None) -> list:
    """Every claim of one derivation."""
    return [prove_claim(derivation, claim, settings) for claim in derivation.claims]


