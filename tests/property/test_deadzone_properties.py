"""Properties of the dead zone over random parameters and commands (paper 001 eqs. 2-6)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from dzsym.model.deadzone import dead_zone, dead_zone_disturbance, dead_zone_numpy, prove_disturbance_bound
from dzsym.testing.strategies import commands, dead_zone_bounds, dead_zones

pytestmark = pytest.mark.property

V = sp.Symbol("v", real=True)


@given(dead_zones(), commands())
def test_decomposition_is_exact(dz, v):
    """u = m v + d(v) exactly, in rational arithmetic."""
    b_r, b_l, m = (sp.Rational(x) for x in (dz.b_r, dz.b_l, dz.m_r))
    v = sp.Rational(v)
    u = dead_zone(v, b_r, b_l, m)
    assert u == m * v + dead_zone_disturbance(v, b_r, b_l, m)


@given(st.data())
def test_disturbance_within_rho(data):
    bounds = data.draw(dead_zone_bounds())
    dz = data.draw(dead_zones(bounds=bounds))
    v = data.draw(commands())
    d = float(dz.disturbance(v))
    assert abs(d) <= float(bounds.rho) * (1 + 1e-12)
    assert abs(d) / dz.slope <= float(dz.tight_bound) * (1 + 1e-12)


@given(dead_zones(equal_slopes=False), commands(), commands())
def test_output_monotone(dz, v1, v2):
    lo, hi = sorted((v1, v2))
    assert dz.evaluate(lo) <= dz.evaluate(hi)


@given(dead_zones(equal_slopes=False), st.lists(commands(), min_size=1, max_size=20))
def test_numpy_agrees_with_symbolic(dz, vs):
    # sympy evaluates the symbolic output in its own 53-bit arithmetic; lambdify would print each
    # parameter with 15 significant digits first, an error of up to 5e-16 relative per parameter that
    # m (v - b) amplifies past the few ulps this comparison is about.
    output = dz.output(V)
    numeric = dz.evaluate(np.array(vs))
    expected = np.array([float(output.subs(V, sp.Float(v))) for v in vs])
    np.testing.assert_allclose(numeric, expected, rtol=1e-14, atol=1e-14)
    assert np.allclose(dead_zone_numpy(vs, dz.b_r, dz.b_l, dz.m_r, dz.m_l), numeric)


@given(dead_zone_bounds())
def test_case_analysis_proves_bound_and_is_tight(bounds):
    proof = prove_disturbance_bound(bounds)
    assert proof.holds
    # The case analysis finds the supremum, which is rho itself (attained at the box's corner).
    assert max(branch.largest_abs for branch in proof.branches) == pytest.approx(float(bounds.rho))
