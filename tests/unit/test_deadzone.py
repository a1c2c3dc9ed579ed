from __future__ import annotations

import pytest
import sympy as sp

from dzsym import DeadZone, DeadZoneBounds, ModelError, prove_disturbance_bound


def test_paper_001_rho_and_conservatism():
    bounds = DeadZoneBounds(b_r=(0.1, 0.6), b_l=(-0.7, -0.1), m=(0.85, 1.25))
    assert float(bounds.rho) == pytest.approx(1.25 * 0.7)
    assert float(bounds.tight_bound) == pytest.approx(0.7)
    assert float(bounds.conservatism) == pytest.approx(1.25 / 0.85)


def test_case_analysis_reports_each_piece():
    bounds = DeadZoneBounds(b_r=(0.1, 0.6), b_l=(-0.7, -0.1), m=(0.85, 1.25))
    proof = prove_disturbance_bound(bounds)
    largest = {branch.condition: branch.largest_abs for branch in proof.branches}
    assert largest["v >= b_r"] == pytest.approx(1.25 * 0.6)
    assert largest["v <= b_l"] == pytest.approx(1.25 * 0.7)
    assert largest["b_l < v < b_r"] == pytest.approx(1.25 * 0.7)


def test_symbolic_dead_zone_pieces():
    v, b_r, m = sp.symbols("v b_r m", positive=True)
    dz = DeadZone(b_r=b_r, b_l=-b_r, m_r=m)
    assert dz.output(2 * b_r) == m * b_r
    assert dz.output(0) == 0


def test_unequal_slopes_refuse_decomposition():
    with pytest.raises(ModelError, match="A2"):
        DeadZone(b_r=0.5, b_l=-0.5, m_r=1.0, m_l=2.0).disturbance(1.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"b_r": 0.0, "b_l": -1.0, "m_r": 1.0}, "b_r"),
        ({"b_r": 1.0, "b_l": 0.2, "m_r": 1.0}, "b_l"),
        ({"b_r": 1.0, "b_l": -1.0, "m_r": -1.0}, "m_r"),
        ({"b_r": 1.0, "b_l": -1.0, "m_r": 1.0, "m_l": 0.0}, "m_l"),
        ({"b_r": float("nan"), "b_l": -1.0, "m_r": 1.0}, "b_r"),
    ],
)
def test_bad_dead_zone_names_field(kwargs, field):
    with pytest.raises(ModelError, match=rf"{field}="):
        DeadZone(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"b_r": (0.6, 0.1), "b_l": (-0.7, -0.1), "m": (0.85, 1.25)}, "b_r"),
        ({"b_r": (0.1, 0.6), "b_l": (-0.1, -0.7), "m": (0.85, 1.25)}, "b_l"),
        ({"b_r": (0.1, 0.6), "b_l": (-0.7, -0.1), "m": (0.0, 1.25)}, "m"),
        ({"b_r": (0.1, 0.6), "b_l": (-0.7, 0.1), "m": (0.85, 1.25)}, "b_l"),
        ({"b_r": 0.5, "b_l": (-0.7, -0.1), "m": (0.85, 1.25)}, "b_r"),
    ],
)
def test_bad_bounds_name_field(kwargs, field):
    with pytest.raises(ModelError, match=rf"{field}"):
        DeadZoneBounds(**kwargs)
