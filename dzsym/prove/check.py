"""Deciding a claim ``V' <= W``: sympy first, then z3 region by region, block by block.

Notes
-----
The order of the provers, each sound on its own:

1. sympy: the residual ``R = V' - W`` is identically zero or nonpositive by sign reasoning on
   the symbols' assumptions;
2. numeric falsification (hypothesis) looks for a candidate counterexample quickly;
3. the residual is split into regions where it is smooth (:mod:`dzsym.prove.regions`); on each,
   sympy's sign reasoning, then z3 on independent blocks of variables, then z3 on the whole
   region. z3 answers ``unsat`` (the region is proved), ``sat`` (a candidate) or ``unknown``
   (a timeout, reported as unknown, never as proved).

A candidate is rationalised and re-evaluated exactly in sympy against every hypothesis, sign
assumption and the original unsplit residual before the claim is called refuted. A claim is
proved only when every region is proved; after a proof the falsifier runs once more as a
cross-check, and a confirmed counterexample then would make the verdict unknown with a note.
"""

from __future__ import annotations

import time
from fractions import Fraction

import sympy as sp
import z3

from dzsym.derive.derivation import PROVED, REFUTED, UNKNOWN, Claim, Derivation
from dzsym.prove.falsify import falsify
from dzsym.prove.regions import conjuncts, split_blocks, split_regions
from dzsym.prove.to_z3 import Z3Translator, assumption_constraints, z3_rational
from dzsym.prove.verdict import RegionVerdict, Verdict

__all__ = ["prove_claim", "prove_derivation", "confirm_counterexample", "ProverSettings"]


class ProverSettings:
    """Budgets for the provers (seconds per z3 query, falsification examples)."""

    def __init__(self, *, query_timeout=20.0, falsify_examples=150, cross_check=True):
        self.query_timeout = query_timeout
        self.falsify_examples = falsify_examples
        self.cross_check = cross_check


def _positive(expr) -> bool:
    return bool(sp.sympify(expr).is_positive)


def _clear_positive_denominator(expr):
    """``num`` with ``expr = num/den`` and ``den > 0`` provably; else ``expr`` unchanged."""
    numerator, denominator = sp.fraction(sp.together(expr))
    if denominator != 1 and _positive(denominator):
        return sp.expand(numerator)
    return expr


class _Z3Context:
    """One translator and the sign assumptions of every symbol it has seen."""

    def __init__(self, timeout):
        self.translate = Z3Translator()
        self.timeout_ms = int(timeout * 1000)
        self.proved_blocks: set = set()

    def solver(self):
        solver = z3.SolverFor("QF_NRA")
        solver.set("timeout", self.timeout_ms)
        return solver

    def assert_all(self, solver, facts, symbols):
        for symbol in sorted(symbols, key=str):
            for fact in assumption_constraints(symbol, self.translate.variable(symbol)):
                solver.add(fact)
        for fact in facts:
            solver.add(self.translate(fact))

    def check(self, facts, goal_positive=None, symbols=()):
        """``sat``/``unsat``/``unknown`` for facts (and ``goal > 0``), with the solver."""
        solver = self.solver()
        every = set(symbols)
        for fact in facts:
            every |= fact.free_symbols
        if goal_positive is not None:
            every |= sp.sympify(goal_positive).free_symbols
        self.assert_all(solver, facts, every)
        if goal_positive is not None:
            solver.add(self.translate(goal_positive) > 0)
        return solver.check(), solver


def _value_to_fraction(value) -> Fraction:
    if z3.is_rational_value(value):
        return Fraction(value.numerator_as_long(), value.denominator_as_long())
    if z3.is_algebraic_value(value):
        return Fraction(value.approx(30).as_fraction())
    raise ValueError(f"unexpected z3 model value {value}")


def _rational_model(context: _Z3Context, solver, symbols) -> dict:
    """Values of ``symbols`` in the solver's model, pinned to short rationals where z3 allows it."""
    model = solver.model()
    point, irrational = {}, []
    for symbol in sorted(symbols, key=str):
        variable = context.translate.variable(symbol)
        value = model.eval(variable, model_completion=True)
        point[symbol] = _value_to_fraction(value)
        if not z3.is_rational_value(value):
            irrational.append(symbol)
    if not irrational:
        return point
    # Irrational (algebraic) values: pin each to a nearby short rational while z3 still agrees.
    for symbol in irrational:
        value = point[symbol]
        variable = context.translate.variable(symbol)
        for digits in (2, 4, 8, 16):
            candidate = Fraction(round(value * 10**digits), 10**digits)
            solver.push()
            solver.add(variable == z3_rational(candidate))
            if solver.check() == z3.sat:
                point[symbol] = candidate
                break
            solver.pop()
        else:
            continue
    model = solver.model()
    return {s: _value_to_fraction(model.eval(context.translate.variable(s), model_completion=True))
            for s in point}


def confirm_counterexample(residual, hypotheses, point: dict):
    """Re-evaluate exactly: every hypothesis and assumption holds and the residual is > 0.

    Returns the exact residual value, or ``None`` when the point is not a counterexample.
    """
    exact = {s: sp.Rational(v.numerator, v.denominator) if isinstance(v, Fraction) else sp.Rational(v)
             for s, v in point.items()}
    for symbol, value in exact.items():
        if symbol.is_positive and not value > 0:
            return None
        if symbol.is_nonnegative and not value >= 0:
            return None
        if symbol.is_negative and not value < 0:
            return None
    missing = (residual.free_symbols.union(*(h.free_symbols for h in hypotheses))) - set(exact)
    if missing:
        return None
    for hypothesis in hypotheses:
        if sp.sympify(hypothesis).xreplace(exact) != sp.true:
            return None
    value = sp.nsimplify(sp.sympify(residual).xreplace(exact))
    if not (value.is_number and value.is_real and value > 0):
        return None
    return value


def _facts(derivation: Derivation, claim: Claim) -> tuple:
    return tuple(c for h in derivation.hypotheses_for(claim) for c in conjuncts(h.relation))


def _prove_region(context, region, facts, all_symbols):
    """Decide one region: returns (verdict, method, blocks, candidate point or None)."""
    residual = sp.expand(region.residual)
    if residual == 0:
        return PROVED, "sympy (identically zero)", 0, None
    if residual.is_nonpositive:
        return PROVED, "sympy (sign)", 0, None
    residual = _clear_positive_denominator(residual)
    local = tuple(facts) + tuple(c for cond in region.conditions for c in conjuncts(cond))
    blocks = split_blocks(residual, local)
    if len(blocks) > 1:
        decided = True
        for block in blocks:
            expression = _clear_positive_denominator(block.expression)
            if expression.is_nonpositive:
                continue
            # Regions repeat blocks (the observer block is the same under every projection switch).
            key = (sp.srepr(expression), frozenset(sp.srepr(f) for f in block.facts))
            if key in context.proved_blocks:
                continue
            answer, _ = context.check(block.facts, expression)
            if answer != z3.unsat:
                decided = False
                break
            context.proved_blocks.add(key)
        if decided:
            return PROVED, "z3 (independent blocks)", len(blocks), None
    answer, solver = context.check(local, residual, symbols=all_symbols)
    if answer == z3.unsat:
        return PROVED, "z3", len(blocks), None
    if answer == z3.sat:
        return REFUTED, "z3 model", len(blocks), _rational_model(context, solver, all_symbols)
    return UNKNOWN, f"z3 {solver.reason_unknown()}", len(blocks), None


def _feasibility(context):
    def feasible(conditions):
        facts = [c for cond in conditions for c in conjuncts(cond)]
        answer, _ = context.check(facts)
        return answer != z3.unsat

    return feasible


def _format_point(point) -> dict:
    return {str(s): str(sp.Rational(v.numerator, v.denominator)) if isinstance(v, Fraction) else str(v)
            for s, v in sorted(point.items(), key=lambda item: str(item[0]))}


def prove_claim(derivation: Derivation, claim: Claim | str, settings: ProverSettings | None = None) -> Verdict:
    """Decide one claim of a derivation; see the module notes for the method."""
    settings = settings or ProverSettings()
    claim = derivation.claim(claim) if isinstance(claim, str) else claim
    started = time.perf_counter()
    hypotheses = derivation.hypotheses_for(claim)
    relations = [h.relation for h in hypotheses]
    facts = _facts(derivation, claim)
    lhs = derivation.lhs(claim)
    residual = lhs - claim.bound
    symbols = residual.free_symbols.union(*(r.free_symbols for r in relations))

    def verdict(kind, method, regions=(), point=None, value=None, note=""):
        return Verdict(
            derivation=derivation.name, claim_id=claim.id, statement=claim.statement, verdict=kind,
            method=method, seconds=time.perf_counter() - started, expected=claim.expect, lhs=lhs,
            bound=claim.bound, residual=residual, hypotheses=tuple(h.name for h in hypotheses),
            regions=tuple(regions), counterexample=None if point is None else _format_point(point),
            residual_value=None if value is None else str(value), note=note,
        )

    expanded = sp.expand(residual)
    if expanded == 0 or expanded.is_nonpositive:
        return verdict(PROVED, "sympy (sign reasoning on the whole residual)")

    def numeric_candidate():
        found = falsify(residual, relations, max_examples=settings.falsify_examples)
        if found is None:
            return None, None
        point = {s: Fraction(v) for s, v in found.items()}
        value = confirm_counterexample(residual, relations, point)
        return (point, value) if value is not None else (None, None)

    if claim.expect == REFUTED:
        point, value = numeric_candidate()
        if point is not None:
            return verdict(REFUTED, "numeric falsification (hypothesis), confirmed exactly", point=point, value=value)

    context = _Z3Context(settings.query_timeout)
    regions = split_regions(residual, feasible=_feasibility(context))
    records, unknown = [], []
    for region in regions:
        tick = time.perf_counter()
        kind, method, blocks, point = _prove_region(context, region, facts, symbols)
        records.append(RegionVerdict(region.label, kind, method, time.perf_counter() - tick, blocks))
        if kind == REFUTED:
            value = confirm_counterexample(residual, relations, point)
            if value is not None:
                return verdict(REFUTED, f"z3 model on region {len(records)}/{len(regions)}, confirmed exactly",
                               records, point, value)
            unknown.append(f"z3 found a point on region '{region.label}' that exact re-evaluation did not confirm")
            records[-1] = RegionVerdict(region.label, UNKNOWN, "unconfirmed z3 model", records[-1].seconds, blocks)
        elif kind == UNKNOWN:
            unknown.append(f"region '{region.label}': {method}")
    if unknown:
        return verdict(UNKNOWN, f"{len(regions)} region(s), {len(unknown)} undecided", records, note="; ".join(unknown))
    methods = sorted({r.method for r in records})
    method = f"{len(regions)} region{'s' if len(regions) != 1 else ''}: " + ", ".join(
        f"{m} x{sum(1 for r in records if r.method == m)}" for m in methods)
    if settings.cross_check:
        point, value = numeric_candidate()
        if point is not None:
            return verdict(UNKNOWN, method, records, point, value,
                           note="the falsifier found a confirmed counterexample to a proved claim: prover bug")
    return verdict(PROVED, method, records)


def prove_derivation(derivation: Derivation, settings: ProverSettings | None = None) -> list:
    """Every claim of one derivation."""
    return [prove_claim(derivation, claim, settings) for claim in derivation.claims]
