"""Teeth: where a hypothesis of a theorem is broken, the property checks must report a violation.

These are not ``xfail``: each asserts that the checker finds the violation, so a checker that
cannot fail would fail here.
"""

from __future__ import annotations

import pytest

from dzsym.load import load_case
from dzsym.simulate.integrate import simulate
from dzsym.testing.properties import check_case, check_in_sets, check_lyapunov_nonincreasing

pytestmark = [pytest.mark.property, pytest.mark.simulation]


@pytest.mark.parametrize("name", ["jasim_t1", "jasim_t2"])
def test_projection_set_excluding_the_true_phi_breaks_v_monotonicity(name):
    """Phi_max = 0.3 < Phi = 1/m = 1: the projection stops Phi_hat short of the truth and V rises."""
    loop = load_case(name).loop  # the paper's sets
    run = simulate(loop, t_final=2.0, dt=1e-4, compiled=False, parameters={"Phi_max": 0.3},
                   initial_state={"Phihat": 0.2})
    lyapunov = check_lyapunov_nonincreasing(run)
    assert not lyapunov.holds, str(lyapunov)
    assert lyapunov.measured > 100 * lyapunov.allowed
    # Projection itself stays exact even with a wrong set.
    assert check_in_sets(run).holds
    assert run["Phihat"].max() <= 0.3


def test_theorem_2_with_psi_sets_tighter_than_the_papers_breaks_v_monotonicity():
    loop = load_case("jasim_t2").loop  # the paper's sets
    run = simulate(loop, t_final=2.0, dt=1e-4, compiled=False,
                   parameters={"Psimax_1": 0.002, "Psimax_2": 0.002, "Psimax_3": 0.002})
    lyapunov = check_lyapunov_nonincreasing(run)
    assert not lyapunov.holds, str(lyapunov)


def test_law_w_with_robust_gain_below_the_weakest_condition_breaks_v_monotonicity():
    """k* = 0 and eps = 0.01: k* + k_d eps = 0.1 < max(b_r, -b_l) = 0.7 for the widest dead zone.

    (With eps = 0.1, k_d eps = 1 alone already covers |d/m| <= 0.7, and V stays monotone even at
    k* = 0: the paper's condition k* >= rho/m_min ignores that margin.)
    """
    law_w = load_case("wang2004")
    # k_star is declared positive, so "no robust term" is the smallest positive gain, not 0.
    adversarial = {"k_star": 1e-9, "epsilon": 0.01, "b_r": 0.6, "b_l": -0.7, "m_r": 0.85, "m_l": 0.85}
    run = simulate(law_w.loop, t_final=4.0, dt=2.5e-5, decimation=2, compiled=False, parameters=adversarial,
                   initial_state={"x_1": 0.0, "x_2": 2.5})
    results = check_case(law_w, run, properties=["bounded", "lyapunov"])
    assert results["bounded"].holds
    assert not results["lyapunov"].holds, str(results["lyapunov"])
    assert results["lyapunov"].measured > 100 * results["lyapunov"].allowed
