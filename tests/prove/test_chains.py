"""Chained claims: a conclusion decided from the claims it cites, soundly, or not proved, saying why."""

from __future__ import annotations

import pytest
import sympy as sp

from dzsym.derive.derivation import PROVED, REFUTED, UNKNOWN, Assumption, Claim, Derivation
from dzsym.errors import DerivationError
from dzsym.prove.suite import verify

pytestmark = pytest.mark.solver

x, d = sp.symbols("x d", real=True)
k, rho, r0 = sp.symbols("k rho r_0", positive=True)
V = x**2 / 2
YOUNG = -k * x**2 / 2 + d**2 / (2 * k)  # x d <= k x^2/2 + d^2/(2k)


DISTURBANCE = (Assumption("disturbance", sp.Abs(d) <= rho),)


def _derivation(*claims, hypotheses=DISTURBANCE):
    return Derivation(name="scalar", title="scalar", source="tests", dynamics={x: -k * x + d}, lyapunov=V,
                      signals=(d,), design=(k, rho, r0), hypotheses=hypotheses, claims=claims)


def _verdicts(derivation, *ids):
    return {v.claim_id: v for v in verify([(derivation, derivation.claim(i)) for i in ids])}


LINK_1 = Claim("L1", YOUNG, "V' <= W1 (Young)")
LINK_2 = Claim("L2", -k * V + rho**2 / (2 * k), "W1 <= -k V + rho^2/(2k)", lhs=YOUNG)


def test_a_chain_of_proved_links_proves_its_conclusion_and_reports_the_chain():
    derivation = _derivation(LINK_1, LINK_2, Claim("U", -k * V + rho**2 / (2 * k), follows=("L1", "L2")))
    verdict = _verdicts(derivation, "U")["U"]
    assert verdict.verdict == PROVED and verdict.passed
    assert [link["claim"] for link in verdict.extras["chain"]] == ["L1", "L2"]
    assert all(link["verdict"] == PROVED for link in verdict.extras["chain"])
    assert "chain of L1 (proved), L2 (proved)" in verdict.method


def test_a_chain_with_one_link_false_does_not_prove_its_conclusion():
    false_link = Claim("L2", -k * V, "W1 <= -k V (the offset forgotten)", lhs=YOUNG)
    derivation = _derivation(LINK_1, false_link, Claim("U", -k * V, follows=("L1", "L2")))
    verdicts = _verdicts(derivation, "L2", "U")
    assert verdicts["L2"].verdict == REFUTED
    conclusion = verdicts["U"]
    assert conclusion.verdict != PROVED and "L2 is refuted" in conclusion.method + conclusion.note
    # The conclusion is false too: the falsifier's point is confirmed on it as written, V' itself.
    assert conclusion.verdict == REFUTED and conclusion.counterexample is not None


def test_links_that_do_not_compose_leave_the_conclusion_undecided_or_refuted():
    # V' <= W1 and W1 <= -k V + rho^2/(2k) say nothing about V' <= -2 k V.
    derivation = _derivation(LINK_1, LINK_2, Claim("U", -2 * k * V, follows=("L1", "L2")))
    conclusion = _verdicts(derivation, "U")["U"]
    assert conclusion.verdict in (UNKNOWN, REFUTED) and "do not imply the conclusion" in conclusion.note


def test_a_link_under_a_hypothesis_the_conclusion_lacks_is_not_discharged():
    tight = Assumption("tight disturbance", sp.Abs(d) <= r0)
    link = Claim("L2", -k * V + r0**2 / (2 * k), lhs=YOUNG, extra=(tight,), without=("disturbance",))
    derivation = _derivation(LINK_1, link, Claim("U", -k * V + r0**2 / (2 * k), follows=("L1", "L2")))
    conclusion = _verdicts(derivation, "U")["U"]
    assert conclusion.verdict != PROVED and "not discharged" in conclusion.note


def test_a_hypothesis_another_link_establishes_is_discharged():
    # E establishes |d| <= r0 from |d| <= rho and rho <= r0; L2 is proved under |d| <= r0 alone.
    hypotheses = (Assumption("disturbance", sp.Abs(d) <= rho), Assumption("design", rho <= r0))
    established = Claim("E", r0, "|d| <= r0", lhs=sp.Abs(d))
    link = Claim("L2", -k * V + r0**2 / (2 * k), lhs=YOUNG, without=("disturbance", "design"),
                 extra=(Assumption("tight disturbance", sp.Abs(d) <= r0),))
    derivation = _derivation(LINK_1, established, link,
                             Claim("U", -k * V + r0**2 / (2 * k), follows=("L1", "E", "L2")), hypotheses=hypotheses)
    conclusion = _verdicts(derivation, "U")["U"]
    assert conclusion.verdict == PROVED, conclusion.note


def test_cycles_and_missing_links_are_refused_on_declaration():
    with pytest.raises(DerivationError, match="cycle: A -> B -> A"):
        _derivation(Claim("A", 0, follows=("B",)), Claim("B", 0, follows=("A",)))
    with pytest.raises(DerivationError, match=r"follows from \['Q'\], which are not claims"):
        _derivation(Claim("A", 0, follows=("Q",)))
    with pytest.raises(DerivationError, match="follows from itself"):
        Claim("A", 0, follows=("A",))
