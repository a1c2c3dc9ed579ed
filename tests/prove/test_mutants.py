"""Mutants of the bundled laws that the checker must refute, each with a confirmed counterexample."""

from __future__ import annotations

from dataclasses import replace

import pytest

import derivations.jasim_t1 as t1
import derivations.jasim_t2 as t2
import derivations.sato2005 as sato
import derivations.wang2004 as wang
from dzsym.derive.variants import drop_hypothesis, expect_refuted, flip_rate
from dzsym.prove.check import prove_claim

pytestmark = pytest.mark.solver


def _refuted(derivation):
    (claim,) = derivation.claims
    verdict = prove_claim(derivation, claim)
    assert verdict.verdict == "refuted", (claim.id, verdict.method, verdict.note)
    assert verdict.counterexample is not None and verdict.passed
    return verdict


@pytest.mark.parametrize("estimate", [*wang.theta_hat, wang.phi_hat], ids=str)
def test_law_w_update_sign_flipped(estimate):
    _refuted(flip_rate(wang.CASE.derivations[0], estimate, claim_id="W1"))


@pytest.mark.parametrize("estimate", [sato.theta_hat[0], sato.phi_hat], ids=str)
def test_law_s_update_sign_flipped(estimate):
    base = sato.CASE.derivations[0].with_claims(sato.CASE.derivations[0].claim("S1"))
    _refuted(flip_rate(base, estimate, claim_id="S1"))


@pytest.mark.parametrize("estimate", [t1.Phi_hat, *t1.Psi_hat], ids=str)
def test_theorem_1_update_sign_flipped(estimate):
    _refuted(flip_rate(t1.CASE.derivations[0], estimate, claim_id="T1"))


def test_theorem_2_beta_update_sign_flipped():
    _refuted(flip_rate(t2.CASE.derivations[0], t2.beta_hat, claim_id="T2"))


def _without_correction(module):
    """The case's derivation rebuilt from its law with the observer's correction term dropped."""
    observer = {z: estimate.rate for z, estimate in t1.observer(t1.SIGNALS, correction=False).items()}
    return module.CASE.rebuild(replace(module.CASE.law, observer=observer)).derivations[0]


@pytest.mark.parametrize("module, claim_id", [(t1, "T1"), (t2, "T2")])
def test_observer_correction_dropped(module, claim_id):
    mutant = expect_refuted(_without_correction(module), claim_id, f"{claim_id}-no-correction")
    _refuted(mutant)


@pytest.mark.parametrize(
    "module, claim_id, hypothesis",
    [(t1, "T1", "Phi projection"), (t1, "T1", "Psi_2 projection"), (t2, "T2", "beta projection"),
     (t2, "T2", "Phi projection")],
)
def test_projection_hypothesis_dropped(module, claim_id, hypothesis):
    _refuted(drop_hypothesis(module.CASE.derivations[0], hypothesis, claim_id=claim_id))


def test_robust_gain_dropped():
    _refuted(drop_hypothesis(wang.CASE.derivations[0], "robust gain", claim_id="W1"))
    _refuted(drop_hypothesis(t1.CASE.derivations[0], "robust gain", claim_id="T1"))


def test_gain_below_weakest_condition_refuted_and_above_proved():
    study = wang.CASE.studies[0]
    fixed = study.derivation.with_hypotheses(
        *[h for h in study.derivation.hypotheses if h.name != "robust gain"])
    below = fixed.substitute({wang.k_star: 0})  # the weakest k* here is rho/m_min - k_d eps ~ 0.0294
    _refuted(expect_refuted(below, "W1", "W1-k-below"))
    above = fixed.substitute({wang.k_star: 0.05})
    assert prove_claim(above, "W1").verdict == "proved"
