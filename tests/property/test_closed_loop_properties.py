"""Property tests of the claims along simulated closed loops, with tolerances from each run's numerics.

For laws W and S on paper 001's plant and theorems 1 and 2 on the LuGre link (``consistent`` sets),
over dead zones inside the example's bounds, initial states in its box and estimates in their sets:
every property the case claims (:mod:`dzsym.testing.properties`: ``V(t) <= V(0)``, the integrated
rate inequality, the level sets of ``V``, ``int s_eps^2 <= V(0)/k_d``, estimates in their sets),
each run twice with the compiled adaptive integrator (at two tolerances, every pointwise side read at
each accepted step) so a failure is told apart from numerical error. ``inconclusive`` (a failure within
4x the estimated error, after one finer rerun) fails the test too: it is never a pass.

The default profile is derandomized; the dead-zone corners are pinned with ``@example`` (``b_r``,
``b_l`` and ``m`` at their bounds, opposite corners, equal slopes) with one draw of unequal slopes
``m_r = m_min``, ``m_l = m_max``: the papers' decomposition ``u = m v + d(v)`` assumes one slope, so
the claims do not cover it, but the properties (with ``V`` built on ``m_r``) held there when measured
(docs/FINDINGS.md), and a change shows here. The two edge draws are pinned too: the largest
disturbance, each design value at its hypothesis' bound (``k* = rho/m_min``), estimates at the ends of
their sets, where the claims have the least slack. ``target()`` steers hypothesis
towards the smallest relative margin of each property (in the thorough profile's random search).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import example, given, note, settings, target

from dzsym.load import load_case
from dzsym.sweep.search import DrawSpace
from dzsym.testing.properties import (
    CHECK_ATOL,
    CHECK_RTOL,
    HOLDS,
    TOLERANCE_RATIO,
    check_draw,
    relative_margin,
)
from dzsym.testing.strategies import LoopDraw, case_draws, edge_draws

pytestmark = [pytest.mark.property, pytest.mark.simulation]

NAMES = ("wang2004", "sato2005", "jasim_t1", "jasim_t2")
#: Generated draws per law beyond the pinned corners, in the derandomized default and ci profiles (3
#: when each draw ran RK4 at dt and dt/2): 300 for law S and theorem 2, whose adaptive pair and checks
#: cost 20-35 ms a draw (100 draws in 2.1 s and 3.4 s, measured at load 9), 30 for law W and theorem 1
#: (about 0.5 s a draw, 37 examples in 19.7 s and 15.6 s: law W's sat switching and theorem 1's
#: observer take many more steps); in the thorough profile, random ones (hypothesis then explores,
#: guided by target()): 1000 and 300.
DRAWS = 30 if settings.default.derandomize else 300
CHEAP_DRAWS = 300 if settings.default.derandomize else 1000


@functools.cache
def case(name):
    return load_case(name)


def corner(name, b_r, b_l, m, *, m_l=None) -> LoopDraw:
    """A dead-zone corner of the law's bounds (0: lower, 1: upper), states and estimates at their box centres."""
    space = DrawSpace(case(name))
    u = np.full(space.size, 0.5)
    u[:3] = (b_r, b_l, m)
    draw = space.to_draw(u)
    parameters = dict(draw.parameters)
    if m_l is not None:
        low, high = map(float, case(name).bounds.m)
        parameters["m_l"] = low + m_l * (high - low)
    return LoopDraw(parameters, draw.initial_state)


def corners(name) -> list:
    """Four corners with equal slopes (all bounds low, all high, and the two with b_r and b_l at opposite
    ends; m at m_min and m_max), and one with unequal slopes (m_r = m_min, m_l = m_max)."""
    return [corner(name, 0, 0, 0), corner(name, 1, 1, 1), corner(name, 1, 0, 0), corner(name, 0, 1, 1),
            corner(name, 1, 1, 0, m_l=1)]


def check(name, draw, *, t_final=None, inside_hypothesis=True):
    law = case(name)
    if inside_hypothesis:
        note(f"{name}: {draw.describe()}")
    found = check_draw(law, parameters=draw.parameters, initial_state=draw.initial_state,
                       t_final=t_final or law.horizons.check)
    for key, result in found.results.items():
        if inside_hypothesis:
            note(str(result))
            if np.isfinite(result.margin):
                target(relative_margin(result), label=f"relative margin of {key}")
    return found


def assert_all_hold(name, found, draw):
    failed = [str(r) for r in found.results.values() if r.outcome != HOLDS]
    assert not failed, f"{name} with {draw.describe()}: " + "; ".join(failed)


def with_corners(name):
    """The dead-zone corners and the two edge draws (design values at their hypotheses' bounds,
    estimates at the ends of their sets, :func:`~dzsym.testing.strategies.edge_draws`) as examples."""
    def decorate(test):
        for draw in reversed(corners(name) + edge_draws(case(name))):
            test = example(draw=draw)(test)
        return test
    return decorate


@settings(max_examples=DRAWS)
@with_corners("wang2004")
@given(draw=case_draws(case("wang2004")))
def test_law_w_claims(draw):
    assert_all_hold("wang2004", check("wang2004", draw), draw)


@settings(max_examples=CHEAP_DRAWS)
@with_corners("sato2005")
@given(draw=case_draws(case("sato2005")))
def test_law_s_claims(draw):
    assert_all_hold("sato2005", check("sato2005", draw), draw)


@settings(max_examples=DRAWS)
@with_corners("jasim_t1")
@given(draw=case_draws(case("jasim_t1")))
def test_theorem_1_claims(draw):
    assert_all_hold("jasim_t1", check("jasim_t1", draw), draw)


@settings(max_examples=CHEAP_DRAWS)
@with_corners("jasim_t2")
@given(draw=case_draws(case("jasim_t2")))
def test_theorem_2_claims(draw):
    assert_all_hold("jasim_t2", check("jasim_t2", draw), draw)


@pytest.mark.parametrize("name", NAMES)
def test_every_result_names_its_proof_step_margin_and_error(name):
    found = check(name, corner(name, 1, 0, 1), inside_hypothesis=False)
    assert set(found.results) == set(case(name).properties)
    claim = case(name).dissipation.claim.split(":")[0]
    for key, result in found.results.items():
        assert result.source, key
        assert key == "in_sets" or result.source.startswith(claim), (key, result.source)
        assert np.isfinite(result.error) and result.tolerance == pytest.approx(4 * result.error), (key, result)
        assert result.margin == pytest.approx(result.allowed - result.measured, abs=1e-9 * max(1.0, result.scale)) \
            or not np.isfinite(result.margin)
    assert found.method == "adaptive"
    assert found.tolerances == ((CHECK_RTOL, CHECK_ATOL), (CHECK_RTOL / TOLERANCE_RATIO, CHECK_ATOL / TOLERANCE_RATIO))


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_all_claims_over_the_full_horizon(name):
    """Every claimed property over the law's full horizon (``horizons.t_final``), 20 draws each."""
    law = case(name)

    @settings(max_examples=20)
    @given(draw=case_draws(law))
    def run(draw):
        assert_all_hold(name, check(name, draw, t_final=law.horizons.t_final), draw)

    run()
