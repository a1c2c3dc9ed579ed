"""The claimed rate read at sampled states, between the states a run visits.

A run of an adaptive law with a boundary layer spends most of its time inside the layer
(``s_eps = 0``; 97% of theorem 1's edge runs), where every term a mistyped update law or observer
correction adds to ``V'`` vanishes, so a run sees such an edit only in its first transient.
The rate inequality is pointwise, so :func:`~dzsym.testing.properties.check_rate_at_states` reads
it at points drawn in the state boxes (widened 1, 3 and 10 times), the estimates' sets and the
horizon: every law must hold there, at random draws and at the edges, and the edits of theorem 1
that no run shows must be violated there beyond rounding.
"""

from __future__ import annotations

import functools
import re
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dzsym.derive.case import STATE_SPREADS
from dzsym.errors import DerivationError
from dzsym.load import load_case
from dzsym.mutate import mutants
from dzsym.simulate.integrate import at_states, simulate
from dzsym.testing.properties import VIOLATED, check_rate_at_states, rate_excess
from dzsym.testing.rate import rate_along_run
from dzsym.testing.strategies import (
    case_draws,
    edge_draws,
    state_points,
    state_ranges,
    tight_hypothesis_values,
)

pytestmark = [pytest.mark.property, pytest.mark.simulation]

LAWS = ["wang2004", "sato2005", "jasim_t1", "jasim_t2", "docs/examples/first_order.py"]


@functools.cache
def case(name):
    return load_case(name)


def mutant(name, description):
    return next(m for m in mutants(case(name)) if m.description == description).case


@pytest.mark.parametrize("name", LAWS)
def test_every_law_holds_its_rate_at_sampled_states_of_its_edge_draws(name):
    law = case(name)
    for index, draw in enumerate(edge_draws(law)):
        result = check_rate_at_states(law, draw, count=1000, seed=index)
        assert result.holds, str(result)


@pytest.mark.parametrize("name", LAWS)
def test_every_law_holds_its_rate_at_sampled_states_of_random_draws(name):
    law = case(name)

    @settings(max_examples=3)
    @given(draw=case_draws(law), seed=st.integers(0, 2**16))
    def holds(draw, seed):
        result = check_rate_at_states(law, draw, count=500, seed=seed)
        assert result.holds, str(result)

    holds()


@pytest.mark.parametrize("description", [
    "Gamma_1 times 2 in the rate of Psihat_1",                        # its regressor Zhat_1 is within 0.02
    "P_1 times 2 in the rate of Zhat_1",                               # half the observer correction
    "term G_1*(-epsilon*sat(s/epsilon) + s)/P_1 dropped from the rate of Zhat_1",  # the correction dropped
])
def test_edits_no_run_shows_are_violated_at_sampled_states(description):
    law, edited = case("jasim_t1"), mutant("jasim_t1", description)
    found = [check_rate_at_states(law, draw, loop=edited.loop, seed=10 * i) for i, draw in enumerate(edge_draws(law))]
    worst = min(found, key=lambda r: r.margin)
    assert worst.outcome == VIOLATED, [str(r) for r in found]
    assert -worst.margin > 1e-8 * worst.scale, str(worst)  # a cross term of the edit, far outside rounding
    assert "Zhat_1=" in worst.detail  # the state it fails at, re-evaluated there:
    exact = float(re.search(r"confirmed at 30 digits: V' - allowed = (\S+)", worst.detail).group(1))
    assert exact == pytest.approx(-worst.margin, rel=1e-6)  # the float margin, less its rounding allowance


def test_a_law_point_reevaluated_at_30_digits_is_within_the_rounding_bound():
    law = case("jasim_t1")
    draw = edge_draws(law)[2]
    t, X = state_points(law, draw, 5, spread=STATE_SPREADS[1], seed=3)
    points = at_states(law.loop, t, X, parameters=draw.parameters)
    along = rate_along_run(law.loop, points)
    for k in range(t.size):
        exact = rate_excess(law, law.loop, t[k], X[:, k], parameters=draw.parameters)
        assert exact <= along.rounding[k] + 1e-12, (k, exact)


def test_outputs_at_states_are_the_runs_outputs_at_its_own_samples():
    loop = case("wang2004").loop
    run = simulate(loop, t_final=0.05, dt=1e-3, compiled=False)
    again = at_states(loop, run.t, run.states().T, parameters=run.parameters)
    for name in loop.outputs:
        assert np.allclose(again[name], run[name], rtol=0, atol=1e-12 * (1 + np.max(np.abs(run[name])))), name
    with pytest.raises(Exception, match="states have shape"):
        at_states(loop, run.t, run.states())


def test_state_points_are_reproducible_and_stay_in_their_ranges():
    law = case("jasim_t1")
    draw = edge_draws(law)[2]
    t, X = state_points(law, draw, 300, spread=STATE_SPREADS[-1], seed=4)
    again = state_points(law, draw, 300, spread=STATE_SPREADS[-1], seed=4)
    assert np.array_equal(t, again[0]) and np.array_equal(X, again[1])
    assert np.all(np.diff(t) >= 0) and 0 <= t[0] and t[-1] <= law.horizons.check
    names = [str(s) for s in law.loop.states]
    ranges = state_ranges(law, draw.parameters, spread=STATE_SPREADS[-1])
    for name, (low, high) in ranges.items():
        row = X[names.index(name)]
        assert np.all((low <= row) & (row <= high)), name
    assert ranges["qdot"] == (-5.0, 5.0)                      # (-0.5, 0.5) widened ten times
    assert ranges["Psihat_1"][1] == state_ranges(law, draw.parameters)["Psihat_1"][1]  # sets are not widened
    assert np.array_equal(X[names.index("z_2")], X[names.index("z_1")])  # a tied copy of one physical state


def test_edge_draws_take_the_robust_gain_at_the_exact_dead_zones_bound():
    law = case("jasim_t1")
    draw = edge_draws(law)[0]
    exact = tight_hypothesis_values(law, draw.parameters)
    # A designer who knew the edge dead zone (m = 1.25, b_l = -0.7) exactly: k* = rho/m_min = 0.7,
    # against rho/m_min = 0.875/0.85 at the declared bounds.
    assert exact == {"m_min": 1.25, "m_max": 1.25, "rho": pytest.approx(0.875)}
    assert draw.parameters["k_star"] == pytest.approx(0.7)
    assert not all(row.holds for row in law.design_check({"k_star": 0.7}))  # outside the declared bounds' cover


def test_a_case_can_keep_the_sampled_states_inside_its_boxes():
    law = case("docs/examples/first_order.py")
    inside = replace(law, state_spreads=(1.0,))
    result = check_rate_at_states(inside, edge_draws(inside)[0], count=200)
    assert result.holds and "spreads 1:" in result.detail
    with pytest.raises(DerivationError, match=r"state_spreads=\(\) must be a non-empty tuple of positive numbers"):
        replace(law, state_spreads=())
    with pytest.raises(DerivationError, match="state_spreads=.*must be"):
        replace(law, state_spreads=(1.0, -3.0))
