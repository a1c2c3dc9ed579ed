"""Proofs that do not depend on how the coordinates are written (issue 14 part 4): theorem 1 in raw error
coordinates (docs/examples/raw_coordinates.py), found and declared changes of variables, and
counterexamples mapped back to the claim's own coordinates and confirmed there."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
import sympy as sp

from dzsym import sat
from dzsym.derive.derivation import PROVED, REFUTED, UNKNOWN, Assumption, Claim, Derivation
from dzsym.load import load_cases
from dzsym.prove.check import ProverSettings, confirm_counterexample, prove_claim
from dzsym.prove.record import verdict_dict

pytestmark = pytest.mark.solver

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "raw_coordinates.py"

x1, x2, x3, d = sp.symbols("x1 x2 x3 d", real=True)
lam, k, eps, rho = sp.symbols("lambda k epsilon rho", positive=True)
S = lam**2 * x1 + 2 * lam * x2 + x3


def _chain(robust_sign=1, coordinates=None, expect=PROVED):
    """A third-order chain in raw error coordinates with a boundary-layer robust law on ``s = Lambda^T x``."""
    s_rate = -k * S - robust_sign * rho * sat(S / eps) + d
    return Derivation(
        name="chain", title="t", source="s",
        dynamics={x1: x2, x2: x3, x3: s_rate - lam**2 * x2 - 2 * lam * x3},
        lyapunov=(S - eps * sat(S / eps)) ** 2 / 2, signals=(d,), design=(k, lam, eps, rho),
        hypotheses=(Assumption("bound", sp.Abs(d) <= rho),),
        claims=(Claim("C", -k * (S - eps * sat(S / eps)) ** 2, expect=expect),), coordinates=coordinates or {})


def _relations(derivation, claim):
    return [h.relation for h in derivation.hypotheses_for(claim)]


def test_a_raw_coordinate_claim_is_proved_in_the_combination_the_prover_finds():
    chain = _chain()
    verdict = prove_claim(chain, chain.claims[0])
    assert verdict.verdict == PROVED, verdict.method + verdict.note
    assert "found by the prover" in verdict.extras["coordinates"] and "replacing x3" in verdict.method


def test_a_flipped_sign_is_refuted_with_a_point_in_the_original_coordinates_confirmed_there():
    chain = _chain(robust_sign=-1)
    claim = chain.claims[0]
    for settings in (ProverSettings(), ProverSettings(falsify_examples=1, cross_check=False)):
        verdict = prove_claim(chain, claim, settings)
        assert verdict.verdict == REFUTED, verdict.method + verdict.note
        assert verdict.extras["coordinates"] and not any(n.startswith("sigma") for n in verdict.counterexample)
        point = {symbol: sp.Rational(verdict.counterexample[symbol.name]) for symbol in (x1, x2, x3, d, lam, k, eps,
                                                                                         rho)}
        assert confirm_counterexample(chain.residual(claim), _relations(chain, claim), point) == sp.Rational(
            verdict.residual_value)


def test_declared_coordinates_are_used_and_named():
    sigma = sp.Symbol("s", real=True)
    chain = _chain(coordinates={sigma: S})
    verdict = prove_claim(chain, chain.claims[0], ProverSettings(coordinates=False))
    assert verdict.verdict == PROVED and "declared" in verdict.extras["coordinates"]
    assert "s = lambda**2*x1 + 2*lambda*x2 + x3" in verdict.method
    assert verdict_dict(verdict)["coordinates"] == verdict.extras["coordinates"]


def test_without_the_search_the_claim_is_decided_as_written():
    chain = _chain()
    verdict = prove_claim(chain, chain.claims[0], ProverSettings(coordinates=False, query_timeout=2.0))
    assert "coordinates" not in verdict.extras and verdict.verdict in (PROVED, UNKNOWN)


def _example(claim_id):
    (case,) = load_cases(str(EXAMPLE))
    return next((d, c) for d, c in case.claims if c.id == claim_id)


def test_theorem_1_in_raw_coordinates_n3_is_proved():
    derivation, claim = _example("T1-raw-3")
    verdict = prove_claim(derivation, claim)
    assert verdict.passed and verdict.verdict == PROVED, verdict.method + verdict.note
    assert "xtilde_3" in verdict.extras["coordinates"]


@pytest.mark.slow
@pytest.mark.parametrize("claim_id", ["T1-raw-4", "T1-raw-3-flipped"])
def test_theorem_1_in_raw_coordinates_n4_and_a_flipped_law(claim_id):
    derivation, claim = _example(claim_id)
    verdict = prove_claim(derivation, claim)
    assert verdict.passed, verdict.method + verdict.note
    if claim.expect == REFUTED:
        point = {symbol: sp.Rational(verdict.counterexample[symbol.name])
                 for symbol in derivation.residual(claim).free_symbols.union(
                     *(r.free_symbols for r in _relations(derivation, claim)))}
        assert confirm_counterexample(derivation.residual(claim), _relations(derivation, claim), point) is not None


@pytest.mark.slow
def test_theorem_1_with_alpha_written_in_raw_coordinates_too():
    """``alpha = (x_d^(n) - Lambda_v^T x_tilde)/w - f0`` spelled out: a second combination, found after ``s``."""
    derivation, claim = _example("T1-raw-3")
    alpha = next(s for s in derivation.signals if s.name == "alpha")
    w = next(s for s in derivation.design if s.name == "w")
    lam_ = next(s for s in derivation.design if s.name == "lambda")
    x_tilde = [s for s in derivation.states if s.name.startswith("xtilde")]
    x_dn, f0 = sp.symbols("x_dn f_0", real=True)
    spelled = {alpha: (x_dn - lam_**2 * x_tilde[1] - 2 * lam_ * x_tilde[2]) / w - f0}
    derivation = replace(derivation, dynamics={k: v.xreplace(spelled) for k, v in derivation.dynamics.items()},
                         signals=(*(s for s in derivation.signals if s != alpha), x_dn, f0))
    verdict = prove_claim(derivation, derivation.claims[0])
    assert verdict.verdict == PROVED, verdict.method + verdict.note
    assert verdict.extras["coordinates"].count(" = ") == 2
