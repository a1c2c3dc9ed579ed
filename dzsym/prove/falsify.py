"""Numeric falsification with hypothesis: a fast first pass and a cross-check, never a proof.

Draws every symbol of a claim from a box that respects its sign assumptions, keeps draws that
satisfy the hypotheses and looks for a positive residual. What it finds is only a candidate: the
caller re-evaluates it exactly before calling the claim refuted.
"""

from __future__ import annotations

import math
import random

import sympy as sp
from hypothesis import HealthCheck, Phase, find, settings
from hypothesis import strategies as st
from hypothesis.errors import NoSuchExample, Unsatisfiable

__all__ = ["falsify"]

_NUMERIC = {
    "sat": lambda c: min(1.0, max(-1.0, c)),
    "sign": lambda c: (c > 0) - (c < 0),
    "Abs": abs,
    "Heaviside": lambda c, h0=0.5: 1.0 if c > 0 else (0.0 if c < 0 else h0),
}


def _box(symbol, scale):
    if symbol.is_positive:
        return st.floats(min_value=1e-3, max_value=scale)
    if symbol.is_nonnegative:
        return st.floats(min_value=0.0, max_value=scale)
    if symbol.is_negative:
        return st.floats(min_value=-scale, max_value=-1e-3)
    return st.floats(min_value=-scale, max_value=scale)


def falsify(residual, hypotheses, *, max_examples=150, scale=10.0, seed=0):
    """A point where every hypothesis holds and ``residual > 0`` (floats), or ``None``."""
    symbols = sorted(set(residual.free_symbols).union(*(h.free_symbols for h in hypotheses)), key=str)
    if not symbols:
        return None
    residual_f = sp.lambdify(symbols, residual, modules=[_NUMERIC, "math"])
    facts_f = [sp.lambdify(symbols, h, modules=[_NUMERIC, "math"]) for h in hypotheses]
    strategy = st.tuples(*[_box(s, scale) for s in symbols])

    def violates(values):
        try:
            if not all(bool(f(*values)) for f in facts_f):
                return False
            value = residual_f(*values)
        except (ZeroDivisionError, OverflowError, ValueError):
            return False
        return math.isfinite(value) and value > 1e-9 * (1 + abs(value))

    try:
        found = find(
            strategy,
            violates,
            settings=settings(
                max_examples=max_examples, database=None, derandomize=True, deadline=None,
                phases=[Phase.generate, Phase.shrink], suppress_health_check=list(HealthCheck),
            ),
            random=random.Random(seed),
        )
    except (NoSuchExample, Unsatisfiable):
        return None
    return dict(zip(symbols, found))
