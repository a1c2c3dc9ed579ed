"""Property tests of the papers' boundedness claims along simulated closed loops.

For laws W and S on paper 001's plant and theorems 1 and 2 on the LuGre link (``sets="consistent"``),
over dead zones drawn inside the example's bounds, initial states in a box and initial estimates
inside their sets: every signal bounded, every estimate inside its set, ``V`` nonincreasing (W, T1,
T2) or Sato's dissipation inequality S2 (law S), and, after a transient, ``x_tilde`` in an enlarged
``Omega_eps``. Tolerances are the stated ones of :mod:`dzsym.testing.properties`.

Steps: law W and S need ``dt = 2.5e-5`` through the violent first 0.1 s from paper 001's ``x(0)``
(``x_2`` peaks near 40 and the regressor ``(x_2^2 + 2 x_1) sin x_2`` makes the loop stiff): at
``dt = 1e-4`` RK4's error at the dead-zone kinks shows as a rise of ``V`` of ~1e-5 relative.
"""

from __future__ import annotations

import functools

import pytest
import sympy as sp
from hypothesis import given, note, settings

from dzsym.load import load_case
from dzsym.simulate.integrate import simulate
from dzsym.testing.properties import check_case
from dzsym.testing.strategies import case_draws

pytestmark = [pytest.mark.property, pytest.mark.simulation]

NAMES = ("wang2004", "sato2005", "jasim_t1", "jasim_t2")


@functools.cache
def case(name):
    return load_case(name)


def draws(name):
    return case_draws(case(name))


def run_and_check(name, draw, *, t_final=None, t_after=None, properties=None, tolerances=None, dt=None):
    law = case(name)
    note(f"{name}: {draw.describe()}")
    run = simulate(law.loop, t_final=t_final or law.horizons.check, dt=dt or law.horizons.dt, compiled=False,
                   parameters=draw.parameters, initial_state=draw.initial_state)
    results = check_case(law, run, t_after=t_after, properties=properties, tolerances=tolerances)
    for result in results.values():
        note(str(result))
    failed = [str(r) for r in results.values() if not r.holds]
    assert not failed, f"{name} with {draw.describe()}: " + "; ".join(failed)
    return results


def short_claims(name):
    """The claimed properties a short run can show (omega_eps is reached only asymptotically)."""
    return [p for p in case(name).properties if p != "omega_eps"]


def reference_period(name) -> float:
    """The period of the law's reference x_d (the error's envelope follows its phase)."""
    loop = case(name).loop
    return float(sp.periodicity(loop.outputs["x_d"], loop.time))


@settings(max_examples=6)
@given(draw=draws("wang2004"))
def test_law_w_bounded_and_v_nonincreasing(draw):
    run_and_check("wang2004", draw, properties=short_claims("wang2004"))


@settings(max_examples=6)
@given(draw=draws("sato2005"))
def test_law_s_bounded_and_dissipative(draw):
    run_and_check("sato2005", draw, properties=short_claims("sato2005"))


@settings(max_examples=6)
@given(draw=draws("jasim_t1"))
def test_theorem_1_bounded_in_sets_and_v_nonincreasing(draw):
    run_and_check("jasim_t1", draw, properties=short_claims("jasim_t1"))


@settings(max_examples=6)
@given(draw=draws("jasim_t2"))
def test_theorem_2_bounded_in_sets_and_v_nonincreasing(draw):
    run_and_check("jasim_t2", draw, properties=short_claims("jasim_t2"))


#: x_tilde enters Omega_eps only asymptotically (s_eps -> 0 by Barbalat's lemma, no rate), and slowly:
#: law W with the drawn dead zone b_r = 0.5, b_l = -0.5, m = 0.875 from x_1(0) = 3 was at 2.4x Omega_eps
#: over t in [10, 12] s, 1.7x after 20 s and 1.3x after 40 s; theorem 2 with b_r = 0.5, b_l = -0.625,
#: m = 1 at 3.7x, 2.7x, 2.4x, 2.2x over successive periods of its reference after t = 10 s, while
#: beta_hat creeps from 0 towards beta = 0.625 (gamma_beta = 1). So the default check is the
#: finite-horizon consequence of the claim: over two periods of the reference after t = 10 s, inside
#: Omega_eps enlarged 2x (tolerance 1), or 5% closer over the second period than over the first
#: (check_omega_eps_approach; windows of whole periods, since the error's envelope follows the
#: reference's phase). It needs no V accuracy: dt = 1e-4.
OMEGA_SHORT = {"t_after": 10.0, "tolerance": 1.0, "dt": 1e-4}
OMEGA_LONG = {"t_after": 10.0, "tolerance": 1.0}


@pytest.mark.parametrize("name", ["wang2004", "jasim_t1", "jasim_t2"])
def test_error_enters_enlarged_omega_eps(name):
    @settings(max_examples=3)
    @given(draw=draws(name))
    def check(draw):
        t_final = round(OMEGA_SHORT["t_after"] + 2 * reference_period(name), 4)
        run_and_check(name, draw, t_final=t_final, t_after=OMEGA_SHORT["t_after"],
                      properties=["omega_eps_approach"],
                      tolerances={"omega_eps_tolerance": OMEGA_SHORT["tolerance"]},
                      dt=OMEGA_SHORT["dt"])

    check()


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_all_claims_over_a_long_horizon(name):
    """Every claimed property over four periods of the reference after t = 10 s, 20 draws each."""
    claimed = [p if p != "omega_eps" else "omega_eps_approach" for p in case(name).properties]
    period = reference_period(name)

    @settings(max_examples=20)
    @given(draw=draws(name))
    def check(draw):
        tolerances = {"omega_eps_tolerance": OMEGA_LONG["tolerance"]}
        if name == "jasim_t2":
            # sgn(s_eps) switches every few steps once beta_hat > beta (sliding on s_eps = 0), and fixed-step
            # RK4 across the switch is only first-order accurate, so V drifts up by an amount that grows
            # with the horizon, not with V: over 72 s at dt = 1e-4 we measured rises of 7.9e-5 (V(0) = 51)
            # and 3.8e-5 (V(0) = 2). The claim itself is proved exactly (T2); here the integration
            # tolerance is stated as an absolute 5e-4 over this horizon.
            tolerances["lyapunov_atol"] = 5e-4
        run_and_check(name, draw, t_final=round(OMEGA_LONG["t_after"] + 4 * period, 4),
                      t_after=OMEGA_LONG["t_after"], properties=claimed, tolerances=tolerances)

    check()
