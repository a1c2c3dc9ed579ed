"""Every claim of THEORY.md is proved; every predicted finding is refuted with a confirmed counterexample."""

from __future__ import annotations

from fractions import Fraction

import pytest
import sympy as sp

from dzsym.load import bundled_cases
from dzsym.prove.check import confirm_counterexample, prove_claim
from dzsym.prove.suite import claims_of

pytestmark = pytest.mark.solver

BUNDLED = {(d.name, c.id): (d, c) for d, c in claims_of(bundled_cases())}


@pytest.fixture(scope="module")
def verdicts():
    return {key: prove_claim(d, c) for key, (d, c) in BUNDLED.items()}


def test_theory_claims_are_proved(verdicts):
    ids = {key[1]: v for key, v in verdicts.items()}
    for claim in ("W1", "S1", "S1-eq21-corrected", "T1", "T2"):
        assert ids[claim].verdict == "proved", ids[claim].note
        assert ids[claim].counterexample is None


@pytest.mark.parametrize("claim_id", ["S1-eq21", "T1-dense-G", "T1-full-B"])
def test_findings_are_refuted_and_confirmed_independently(verdicts, claim_id):
    verdict = next(v for (name, cid), v in verdicts.items() if cid == claim_id)
    assert verdict.verdict == "refuted" and verdict.passed
    derivation, claim = next(BUNDLED[key] for key in BUNDLED if key[1] == claim_id)
    symbols = {str(s): s for s in derivation.declared}
    point = {symbols[name]: sp.Rational(value) for name, value in verdict.counterexample.items()}
    # Re-derive the residual and evaluate it ourselves, exactly.
    residual = derivation.residual(claim).xreplace(point)
    assert residual.is_number and residual > 0
    for hypothesis in derivation.hypotheses_for(claim):
        assert hypothesis.relation.xreplace(point) == sp.true, hypothesis.name


def test_eq21_refutation_needs_gamma_inf_above_one(verdicts):
    verdict = next(v for (_, cid), v in verdicts.items() if cid == "S1-eq21")
    assert sp.Rational(verdict.counterexample["gamma_inf"]) > 1


def test_confirmation_rejects_points_that_break_a_hypothesis():
    derivation, claim = next(BUNDLED[key] for key in BUNDLED if key[1] == "S1-eq21")
    verdict = prove_claim(derivation, claim)
    point = {next(s for s in derivation.declared if str(s) == k): Fraction(v)
             for k, v in verdict.counterexample.items()}
    residual = derivation.residual(claim)
    relations = [h.relation for h in derivation.hypotheses_for(claim)]
    assert confirm_counterexample(residual, relations, point) is not None
    k_d = next(s for s in point if str(s) == "k_d")
    broken = dict(point)
    broken[k_d] = Fraction(-1)  # violates k_d > 0
    assert confirm_counterexample(residual, relations, broken) is None
