"""The facts dzsym supplies about smooth functions, each checked at many points with arb enclosures; the
enclosures themselves against mpmath; the branch and bound's budgets; and a wrong fact, injected, that
makes a false claim provable (so the facts matter)."""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction

import mpmath
import pytest
import sympy as sp
from flint import arb

from dzsym.derive.derivation import Claim, Derivation
from dzsym.model.smooth import FACTS, PAIR_FACTS, POLYCARPOU_IOANNOU, FunctionFact, abstract
from dzsym.prove.check import ProverSettings, confirm_counterexample, prove_claim
from dzsym.prove.enclosure import (
    decide_on_boxes,
    enclose,
    interval,
    point_decides,
    point_enclosure,
    polycarpou_ioannou_supremum,
    premise_box,
)

a, y, y2 = sp.symbols("a y y2", real=True)
FUNCTIONS = {"sin": sp.sin, "cos": sp.cos, "exp": sp.exp, "log": sp.log, "tanh": sp.tanh, "atan": sp.atan}
#: Points across scales, with the small ones where the Taylor bounds are tight and the large ones where they are
#: loose (``--thorough`` adds every multiple of 1/8 in [-50, 50]).
POINTS = sorted({Fraction(k, 4) for k in range(-80, 81)} | {Fraction(s, 10**e) for s in (-1, 1) for e in range(1, 9)}
                | {Fraction(s * v) for s in (-1, 1) for v in (25, 75, 100, 300, 1000)})
DENSE = sorted(set(POINTS) | {Fraction(k, 8) for k in range(-400, 401)})


def _conjuncts(relation):
    return relation.args if isinstance(relation, sp.And) else (relation,)


def _check(relation, point) -> None:
    for part in _conjuncts(relation):
        for bits in (200, 1000, 4000):  # tanh(1000) > -1 holds by 2e-869: only ~3000 bits show it
            decided = point_decides(part, point, bits=bits)
            if decided is not None:
                break
        if isinstance(part, sp.Eq):
            assert decided is not False, f"{part} false at {point}"  # an identity: the ball holds 0
        else:
            assert decided is True, f"{part} not proved at {point}"


def _check_fact(fact, points) -> None:
    function = FUNCTIONS[fact.function]
    points = [p for p in points if p > 0] if fact.function == "log" else points
    for value in points:
        relation = fact.relation(a, function(a)).xreplace({a: sp.Rational(value.numerator, value.denominator)})
        if relation in (sp.true, sp.false):
            assert relation == sp.true, f"{fact.name} false at a = {value}"
            continue
        _check(relation, {})


@pytest.mark.parametrize("fact", [f for facts in FACTS.values() for f in facts], ids=lambda f: f.name)
def test_each_fact_holds_at_many_points_by_enclosure(fact):
    _check_fact(fact, POINTS)


@pytest.mark.slow
@pytest.mark.parametrize("fact", [f for facts in FACTS.values() for f in facts], ids=lambda f: f.name)
def test_each_fact_holds_at_dense_points_by_enclosure(fact):
    _check_fact(fact, DENSE)


@pytest.mark.parametrize("pair", PAIR_FACTS, ids=lambda p: p[2].name)
def test_each_pair_fact_holds_at_many_points(pair):
    first, second, fact = pair
    for value in POINTS:
        q = sp.Rational(value.numerator, value.denominator)
        relation = fact.relation(q, FUNCTIONS[first](q), FUNCTIONS[second](q))
        if relation not in (sp.true, sp.false):
            _check(relation, {})


@pytest.mark.parametrize("exponent", [sp.Rational(1, 2), sp.Rational(3, 2), sp.Rational(-1, 2), sp.Rational(2, 3)])
def test_power_facts_hold_at_many_points(exponent):
    x = sp.Symbol("x", real=True)
    abstraction = abstract(x**exponent)
    (variable,) = abstraction.variables
    for value in [p for p in POINTS if p > 0]:
        q = sp.Rational(value.numerator, value.denominator)
        for fact in abstraction.facts:
            relation = fact.relation.xreplace({variable: q**exponent}).xreplace({x: q})
            if relation not in (sp.true, sp.false):
                _check(relation, {})
            else:
                assert relation == sp.true, fact.name


def test_polycarpou_ioannou_constant_is_a_proved_upper_bound():
    supremum = polycarpou_ioannou_supremum()  # W(1/e), an arb ball
    kappa = arb(int(POLYCARPOU_IOANNOU.p)) / int(POLYCARPOU_IOANNOU.q)
    assert supremum < kappa and supremum > arb("0.2784")  # rounded up, and by less than 1e-4
    assert abs(float(supremum) - float(mpmath.lambertw(1 / mpmath.e).real)) < 1e-14
    # The lemma itself on |a| <= 30 by the branch and bound; beyond, |a| - a tanh a = 2|a|/(e^(2|a|) + 1) < 1e-24.
    decision = decide_on_boxes(sp.Abs(a) - a * sp.tanh(a) - POLYCARPOU_IOANNOU, [], {a: (Fraction(-30), Fraction(30))},
                               max_boxes=20000, seconds=60)
    assert decision.verdict == "proved", decision.reason
    assert enclose(2 * 30 / (sp.exp(60) + 1), {}) < arb("1e-24")


def test_enclosures_hold_mpmath_values():
    x, z = sp.symbols("x z", real=True)
    exprs = [sp.sin(x) * sp.exp(z) - sp.tanh(x * z), sp.atan(x) ** 2 + sp.cos(z) / (1 + x**2),
             sp.sqrt(1 + x**2) * sp.log(2 + z**2), x**3 - x * z + sp.Rational(1, 3), sp.Abs(x - z) * sp.sin(z)]
    boxes = [(Fraction(-2), Fraction(-1), Fraction(0), Fraction(1, 2)), (Fraction(1, 3), Fraction(3), Fraction(-5),
                                                                         Fraction(5))]
    for expr in exprs:
        function = sp.lambdify((x, z), expr, modules="mpmath")
        for low_x, high_x, low_z, high_z in boxes:
            ball = enclose(expr, {x: interval(low_x, high_x), z: interval(low_z, high_z)})
            assert ball.is_finite(), expr
            for i in range(11):
                for j in range(11):
                    px = low_x + (high_x - low_x) * Fraction(i, 10)
                    pz = low_z + (high_z - low_z) * Fraction(j, 10)
                    value = function(mpmath.mpf(px.numerator) / px.denominator,
                                     mpmath.mpf(pz.numerator) / pz.denominator)
                    assert ball.lower() <= arb(str(value)) + arb("1e-12"), (expr, px, pz)
                    assert arb(str(value)) - arb("1e-12") <= ball.upper(), (expr, px, pz)


def test_a_point_is_a_counterexample_only_when_its_enclosure_is_positive():
    x = sp.Symbol("x", real=True)
    identity = sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1  # 0 everywhere; floats may round it above 0
    assert confirm_counterexample(identity, [], {x: Fraction(1, 3)}) is None
    assert point_enclosure(identity, {x: Fraction(1, 3)}).contains(0)
    assert confirm_counterexample(sp.sin(x) - sp.Rational(1, 2), [], {x: Fraction(1)}) is not None
    assert confirm_counterexample(sp.log(x), [], {x: Fraction(-2)}) is None  # undefined there
    assert confirm_counterexample(sp.sqrt(x) + 1, [x <= 0], {x: Fraction(-1)}) is None


def test_the_branch_and_bound_says_unknown_on_its_budget_never_proved():
    x = sp.Symbol("x", real=True)
    # x sin x - x^2 touches 0 at 0 to fourth order and its Hessian's enclosure does not prove it there.
    decision = decide_on_boxes(x * sp.sin(x) - x**2, [], {x: (Fraction(-2), Fraction(3))}, max_boxes=300)
    assert decision.verdict == "unknown" and decision.unresolved and "budget" in decision.reason
    assert premise_box({x}, [x <= 1])[1] == [x]  # no lower bound: unbounded


def _wrong_sin_table():
    """The facts with sin's range stated wrongly as sin a <= 1/2."""
    wrong = FunctionFact("sin range", "sin", "-1 <= sin a <= 1/2 (WRONG)", "injected by a test",
                         lambda a, y: sp.And(y >= -1, y <= sp.Rational(1, 2)))
    return {**FACTS, "sin": (wrong, *FACTS["sin"][1:])}


@pytest.mark.solver
def test_a_wrong_fact_makes_a_false_claim_provable():
    x = sp.Symbol("x", real=True)
    derivation = Derivation(name="sin-half", title="sin x <= 1/2", source="a test", dynamics={x: -x},
                            lyapunov=x**2 / 2, claims=(Claim("sin-half", sp.Rational(1, 2), "sin x <= 1/2",
                                                             lhs=sp.sin(x), expect="refuted"),))
    claim = derivation.claims[0]
    honest = prove_claim(derivation, claim, ProverSettings(falsify_examples=1, cross_check=False))
    assert honest.verdict == "refuted"  # from the true facts: a z3 point, confirmed by enclosure, or the boxes
    fooled = prove_claim(derivation, claim, ProverSettings(smooth_facts=_wrong_sin_table(), cross_check=False,
                                                           falsify_examples=1))
    assert fooled.verdict == "proved"  # the facts are what the proof rests on
    assert any("WRONG" in f["statement"] for f in fooled.extras["facts"])
    # Claimed true, the cross-check's falsifier (after the proof) sees it: unknown, never proved.
    caught = prove_claim(derivation, replace(claim, expect="proved"), ProverSettings(smooth_facts=_wrong_sin_table()))
    assert caught.verdict == "unknown" and "prover bug" in caught.note


@pytest.mark.solver
def test_undecided_without_a_box_is_unknown_with_the_reason():
    # atan x <= 1.5 fails only for x > 14.1, beyond the falsifier's draws; the facts allow a model that no
    # real x confirms, and with no bound on x there is no box for the enclosures: unknown, saying so.
    x = sp.Symbol("x", real=True)
    derivation = Derivation(name="atan", title="atan x <= 1.5", source="a test", dynamics={x: -x},
                            lyapunov=x**2 / 2, claims=(Claim("atan", sp.Rational(3, 2), "atan x <= 1.5",
                                                             lhs=sp.atan(x)),))
    verdict = prove_claim(derivation, derivation.claims[0], ProverSettings(falsify_examples=20))
    assert verdict.verdict == "unknown"
    assert "needs a numeric bound on x" in verdict.note
