"""The corpus of textbook claims with smooth functions: every claim decided as labelled, every counterexample
re-validated with mpmath's interval arithmetic (code that shares nothing with dzsym's enclosures).

The re-validation recomputes ``V'`` by the chain rule, evaluates the residual and each hypothesis at the
counterexample with ``mpmath.iv`` (``tanh`` written with ``exp``, which ``mpmath.iv`` has; ``atan``, which
it lacks, with mpmath at 50 digits and a margin far above their error), and checks the sign assumptions.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import mpmath
import pytest
import sympy as sp
from mpmath import iv

from dzsym.load import load_cases
from dzsym.prove.check import ProverSettings, prove_claim
from dzsym.prove.record import verdict_dict

pytestmark = pytest.mark.solver

CORPUS = Path(__file__).parent / "corpus" / "smooth.py"
PAIRS = [(d, c) for case in load_cases(str(CORPUS)) for d, c in case.claims]
#: The true claims only the branch and bound on enclosures decides (the facts are too weak on their boxes).
BY_ENCLOSURES = {"sine-damping-box", "one-minus-cos-quadratic", "exp-quadratic"}


def _interval_functions():
    return {"sin": iv.sin, "cos": iv.cos, "exp": iv.exp, "log": iv.log, "sqrt": iv.sqrt, "Abs": abs,
            "tanh": lambda a: 1 - 2 / (iv.exp(2 * a) + 1), "mpf": iv.mpf}


def _value(expr, point):
    """``expr`` at ``point`` in mpmath.iv (an interval), or at 50 digits where a function lacks one."""
    symbols = sorted(point, key=str)
    if expr.has(sp.atan):
        with mpmath.workdps(50):
            value = sp.lambdify(symbols, expr, modules="mpmath")(*[mpmath.mpf(v.p) / v.q for v in
                                                                    (point[s] for s in symbols)])
            return iv.mpf([value - mpmath.mpf(10) ** -40, value + mpmath.mpf(10) ** -40])
    function = sp.lambdify(symbols, expr, modules=[_interval_functions(), "mpmath"])
    saved, iv.dps = iv.dps, 40
    try:
        return function(*[iv.mpf(int(point[s].p)) / int(point[s].q) for s in symbols])
    finally:
        iv.dps = saved


def _holds(relation, point) -> bool:
    difference = _value(relation.lhs - relation.rhs, point)
    if isinstance(relation, (sp.LessThan, sp.StrictLessThan)):
        return difference.b <= 0 if isinstance(relation, sp.LessThan) else difference.b < 0
    if isinstance(relation, (sp.GreaterThan, sp.StrictGreaterThan)):
        return difference.a >= 0 if isinstance(relation, sp.GreaterThan) else difference.a > 0
    raise AssertionError(f"no interval check for {relation}")


def _revalidate(derivation, claim, counterexample) -> None:
    symbols = {}
    for expr in [derivation.lyapunov, claim.bound, *derivation.dynamics.values(),
                 *(h.relation for h in derivation.hypotheses), *(h.relation for h in claim.extra),
                 *([claim.lhs] if claim.lhs is not None else [])]:
        symbols.update({str(s): s for s in sp.sympify(expr).free_symbols})
    point = {symbols[name]: sp.Rational(value) for name, value in counterexample.items()}
    for symbol, value in point.items():
        for assumption, holds in {"positive": value > 0, "nonnegative": value >= 0, "negative": value < 0,
                                  "nonpositive": value <= 0}.items():
            if getattr(symbol, f"is_{assumption}"):
                assert holds, f"{symbol} = {value} breaks its assumption {assumption}"
    v_dot = sum(sp.diff(derivation.lyapunov, state) * rate for state, rate in derivation.dynamics.items())
    residual = (v_dot if claim.lhs is None else claim.lhs) - claim.bound
    value = _value(residual, point)
    assert value.a > 0, f"residual {value} at the counterexample is not > 0"
    dropped = set(claim.without)
    for hypothesis in [*(h for h in derivation.hypotheses if h.name not in dropped), *claim.extra]:
        parts = hypothesis.relation.args if isinstance(hypothesis.relation, sp.And) else (hypothesis.relation,)
        assert all(_holds(part, point) for part in parts), hypothesis.name


@pytest.fixture(scope="module")
def verdicts():
    return [(d, c, prove_claim(d, c, ProverSettings())) for d, c in PAIRS]


def test_the_corpus_is_what_docs_corpus_says():
    true = [c for _, c in PAIRS if c.expect == "proved"]
    false = [c for _, c in PAIRS if c.expect == "refuted"]
    assert len(true) >= 20 and len(false) >= 20
    for _, claim in PAIRS:  # each labelled by a hand proof (true) or a witness point (false)
        assert ("(proof:" in claim.statement) == (claim.expect == "proved"), claim.id
        assert ("(witness:" in claim.statement) == (claim.expect == "refuted"), claim.id


def test_every_claim_decided_as_labelled_and_every_counterexample_revalidated(verdicts):
    wrong = [f"{c.id}: {v.verdict} ({v.method}; {v.note})" for _, c, v in verdicts if v.verdict != c.expect]
    assert not wrong
    for derivation, claim, verdict in verdicts:
        if verdict.verdict == "refuted":
            _revalidate(derivation, claim, verdict.counterexample)


def test_the_enclosures_decide_what_the_facts_cannot(verdicts):
    by_boxes = {c.id for _, c, v in verdicts if v.verdict == "proved" and "branch and bound" in v.method}
    assert by_boxes == BY_ENCLOSURES
    for _, claim, verdict in verdicts:
        if claim.id in BY_ENCLOSURES:
            boxes = verdict.extras["boxes"]
            assert boxes["verdict"] == "proved" and boxes["proved"]
            hows = {b["how"] for b in boxes["proved"]}
            assert "Taylor form at 0" in hows  # the origin, where the residual touches 0, is not split forever


def test_verdicts_list_the_facts_with_their_sources(verdicts):
    for _, claim, verdict in verdicts:
        if claim.id == "tanh-lemma":
            record = verdict_dict(verdict)
            names = [f["name"] for f in record["facts"]]
            assert any(n.startswith("Polycarpou-Ioannou") for n in names)
            assert all(f["source"] and f["statement"] for f in record["facts"])
            assert any("tanh" in application for application in record["abstraction"].values())


def test_a_claim_is_decided_only_where_defined(verdicts):
    decided = {c.id: v for _, c, v in verdicts}
    assert decided["log-one-minus"].verdict == "proved"
    assert any(f["name"].startswith("domain of log") for f in decided["log-one-minus"].extras["facts"])
    point = {k: Fraction(v) for k, v in decided["log-one-minus-twice"].counterexample.items()}
    assert all(abs(v) < 1 for v in point.values())  # inside the domain |x| < 1
