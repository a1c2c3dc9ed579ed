"""Hypothesis strategies for dead-zone parameters, bounds and commands.

Built by construction (``@st.composite``), not by ``assume``, so every draw is valid.
"""

from __future__ import annotations

from hypothesis import strategies as st

from dzsym.model.deadzone import DeadZone, DeadZoneBounds

__all__ = ["finite_floats", "dead_zone_bounds", "dead_zones", "commands"]


def finite_floats(min_value, max_value):
    """Finite floats in ``[min_value, max_value]`` (no NaN, no infinity)."""
    return st.floats(min_value=min_value, max_value=max_value, allow_nan=False, allow_infinity=False)


@st.composite
def dead_zone_bounds(draw, *, largest=5.0):
    """Random admissible :class:`DeadZoneBounds` (``0 < min <= max`` for ``b_r`` and ``m``, ``b_l < 0``)."""
    b_r = sorted(draw(st.lists(finite_floats(1e-3, largest), min_size=2, max_size=2)))
    b_l = sorted(draw(st.lists(finite_floats(-largest, -1e-3), min_size=2, max_size=2)))
    m = sorted(draw(st.lists(finite_floats(1e-2, largest), min_size=2, max_size=2)))
    return DeadZoneBounds(b_r=tuple(b_r), b_l=tuple(b_l), m=tuple(m))


@st.composite
def dead_zones(draw, *, bounds: DeadZoneBounds | None = None, equal_slopes=True):
    """A :class:`DeadZone` inside ``bounds`` (drawn too when omitted)."""
    bounds = draw(dead_zone_bounds()) if bounds is None else bounds
    b_r = draw(finite_floats(*map(float, bounds.b_r)))
    b_l = draw(finite_floats(*map(float, bounds.b_l)))
    m_r = draw(finite_floats(*map(float, bounds.m)))
    m_l = m_r if equal_slopes else draw(finite_floats(*map(float, bounds.m)))
    return DeadZone(b_r=b_r, b_l=b_l, m_r=m_r, m_l=m_l)


def commands(*, largest=50.0):
    """Dead-zone commands ``v``."""
    return finite_floats(-largest, largest)
