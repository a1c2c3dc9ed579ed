"""Weakest conditions, timeouts as unknown, and the falsifier as a cross-check only."""

from __future__ import annotations

import pytest
import sympy as sp
import z3

import derivations.wang2004 as wang
from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation
from dzsym.prove.check import ProverSettings, prove_claim
from dzsym.prove.falsify import falsify
from dzsym.prove.weakest import run_study

pytestmark = pytest.mark.solver


def test_weakest_k_star_for_w1():
    bound_only, exact = wang.CASE.studies
    rho, m_min, k_d, eps = 1.25 * 0.7, 0.85, 10.0, 0.1
    result = run_study(bound_only)
    # Analytically the claim needs k* + k_d eps >= rho/m_min: the paper's condition forgets k_d eps.
    assert result.proved_at == pytest.approx(rho / m_min - k_d * eps, abs=2e-3)
    assert result.refuted_at < result.proved_at and result.counterexample is not None
    tight = run_study(exact)
    # With the exact dead zone, |d/m| <= max(b_r, -b_l) = 0.7 without the factor m_max/m_min.
    assert tight.proved_at == pytest.approx(0.7 - k_d * eps, abs=2e-3)


def _toy(bound, *, hypotheses=(), expect="proved"):
    x, c = sp.Symbol("x", real=True), sp.Symbol("c", positive=True)
    return Derivation(
        name="toy", title="toy", source="test", dynamics={x: -c * x}, lyapunov=x**2 / 2,
        design=(c,), hypotheses=tuple(hypotheses), claims=(Claim("C", bound(x, c), expect=expect),),
    ), x, c


def test_timeout_is_unknown_never_proved(monkeypatch):
    d = sp.Symbol("d", real=True)
    x, c = sp.Symbol("x", real=True), sp.Symbol("c", positive=True)
    derivation = Derivation(name="toy", title="toy", source="test", dynamics={x: -c * x + d}, lyapunov=x**2 / 2,
                            signals=(d,), design=(c,), claims=(Claim("C", -c * x**2 / 2 + d**2 / (2 * c)),))
    assert prove_claim(derivation, "C").verdict == "proved"
    monkeypatch.setattr(z3.Solver, "check", lambda self, *a: z3.unknown)
    verdict = prove_claim(derivation, "C", ProverSettings(cross_check=False, fallback=False))
    assert verdict.verdict == "unknown"
    assert "undecided" in verdict.method
    # With the cvc5 fallback on, cvc5 decides it and the region says so.
    verdict = prove_claim(derivation, "C", ProverSettings(cross_check=False))
    assert verdict.verdict == "proved" and all(r.method.startswith("cvc5") for r in verdict.regions)
    # Both solvers undecided: still unknown, never proved.
    import cvc5.pythonic

    monkeypatch.setattr(cvc5.pythonic.Solver, "check", lambda self, *a: cvc5.pythonic.unknown)
    verdict = prove_claim(derivation, "C", ProverSettings(cross_check=False))
    assert verdict.verdict == "unknown" and "cvc5" in verdict.note


def test_sympy_decides_simple_claims_without_z3():
    derivation, x, c = _toy(lambda x, c: -c * x**2)
    verdict = prove_claim(derivation, "C")
    assert verdict.verdict == "proved" and verdict.method.startswith("sympy")


def test_narrow_counterexample_found_by_z3_not_by_sampling():
    # V' = -c x^2 <= -c x^2 + (x - 3)^2 * 0 ... false only on the thin set 2.999 < x < 3.001 with c > 1000.
    derivation, x, c = _toy(lambda x, c: -c * x**2 - sp.Piecewise((1, sp.And(x > 2.999, x < 3.001, c > 1000)), (0, True)),
                            expect=REFUTED)
    residual = derivation.residual(derivation.claims[0])
    assert falsify(residual, [], max_examples=50) is None
    verdict = prove_claim(derivation, "C")
    assert verdict.verdict == "refuted" and "z3" in verdict.method
    assert 2.999 < float(sp.Rational(verdict.counterexample["x"])) < 3.001


def test_hypothesis_makes_the_difference():
    d = sp.Symbol("d", real=True)
    x, c = sp.Symbol("x", real=True), sp.Symbol("c", positive=True)
    common = dict(name="toy", title="toy", source="test", dynamics={x: -c * x + d}, lyapunov=x**2 / 2,
                  signals=(d,), design=(c,))
    bound = -c * x**2 + sp.Abs(x)
    with_bound = Derivation(**common, hypotheses=(Assumption("small", sp.Abs(d) <= 1),), claims=(Claim("C", bound),))
    assert prove_claim(with_bound, "C").verdict == "proved"
    without = Derivation(**common, claims=(Claim("C", bound, expect=REFUTED),))
    verdict = prove_claim(without, "C")
    assert verdict.verdict == "refuted"
    assert abs(float(sp.Rational(verdict.counterexample["d"]))) > 1
