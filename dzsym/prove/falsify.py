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

from dzsym.model.semantics import numeric_functions, sign_assumptions

__all__ = ["falsify"]

_NUMERIC = numeric_functions()


def _box(symbol, scale):
    """Draws for ``symbol`` inside every sign assumption it carries (see ``semantics.SIGN_ASSUMPTIONS``)."""
    facts = set(sign_assumptions(symbol))
    if "zero" in facts:
        return st.just(0.0)
    low, high = -scale, scale
    if "positive" in facts:
        low = 1e-3
    elif "nonnegative" in facts:
        low = 0.0
    if "negative" in facts:
        high = -1e-3
    elif "nonpositive" in facts:
        high = 0.0
    if "integer" in facts:
        low_i = 1 if "positive" in facts else math.ceil(low)
        high_i = -1 if "negative" in facts else math.floor(high)
        draws = st.integers(min_value=low_i, max_value=high_i)
        if "nonzero" in facts:
            draws = draws.filter(lambda v: v != 0)
        return draws.map(float)
    draws = st.floats(min_value=low, max_value=high)
    if "nonzero" in facts:
        draws = draws.filter(lambda v: v != 0)
    return draws


def falsify(residual, hypotheses, *, max_examples=150, scale=10.0, seed=0):
    """A point where every hypothesis holds and ``residual > 0`` (floats), or ``None``."""
    symbols = sorted(set(residual.free_symbols).union(*(h.free_symbols for h in hypotheses)), key=str)
    if not symbols:
        return None
    # Positional dummies: two symbols with one name (and different assumptions) stay two arguments.
    dummies = [sp.Dummy(f"a{i}") for i in range(len(symbols))]
    rename = dict(zip(symbols, dummies))
    residual_f = sp.lambdify(dummies, sp.sympify(residual).xreplace(rename), modules=[_NUMERIC, "math"])
    facts_f = [sp.lambdify(dummies, sp.sympify(h).xreplace(rename), modules=[_NUMERIC, "math"]) for h in hypotheses]
    strategy = st.tuples(*[_box(s, scale) for s in symbols])

    def violates(values):
        try:
            if not all(bool(f(*values)) for f in facts_f):
                return False
            value = residual_f(*values)
        except (ZeroDivisionError, OverflowError, ValueError, TypeError):
            return False  # undefined there (a pole, a Piecewise without an otherwise branch)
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
