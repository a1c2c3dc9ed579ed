"""Interval arithmetic in CasADi (dzsym.codegen.intervals): every value in the box lies in the enclosure."""

from __future__ import annotations

import casadi
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from dzsym.codegen.intervals import IntervalTranslator
from dzsym.errors import UnsupportedExpressionError
from dzsym.model.filtered_error import sat

a, b, x = sp.symbols("a b x", real=True)
EXPRESSIONS = [
    a * b - a / b + x * a**2,
    (x - a / b) ** 2 / 2 + sp.Abs(1 / b) * x,
    sp.Max(-a, b) - sp.Min(a, x) + sp.exp(a) * sat(x / b),
    sp.Piecewise((b * (x - a), a <= x), (0, True)) / b,
    sp.Piecewise((a, sp.And(a < x, b > 0)), (b**3, x < b), (x, True)),
    sp.sqrt(b**2) + sp.sin(a) * x + sp.tanh(a - b),
    (a - b) ** -2,
]

ends = st.floats(-3, 3, allow_nan=False)


@st.composite
def boxes(draw):
    lo_a, width_a, lo_b, width_b = draw(ends), draw(st.floats(0, 2)), draw(ends), draw(st.floats(0, 2))
    u, w = draw(st.floats(0, 1)), draw(st.floats(0, 1))
    return (lo_a, lo_a + width_a), (lo_b, lo_b + width_b), (lo_a + u * width_a, lo_b + w * width_b), draw(ends)


def _enclosure(expr):
    X = casadi.SX.sym("x")
    box = casadi.SX.sym("box", 4)
    translator = IntervalTranslator({x: X}, {a: (box[0], box[1]), b: (box[2], box[3])})
    lo, hi = translator(expr)
    return casadi.Function("enclosure", [X, box], [lo, hi])


ENCLOSURES = [_enclosure(e) for e in EXPRESSIONS]


@pytest.mark.parametrize("index", range(len(EXPRESSIONS)))
@given(boxes())
def test_every_value_in_the_box_is_enclosed(index, drawn):
    (a_lo, a_hi), (b_lo, b_hi), (a_at, b_at), x_at = drawn
    exact = EXPRESSIONS[index].xreplace({a: a_at, b: b_at, x: x_at})
    try:
        value = float(exact)
    except (TypeError, ZeroDivisionError):
        return  # undefined there (a division by zero): nothing to enclose
    if value != value or abs(value) == float("inf"):
        return
    lo, hi = (float(v) for v in ENCLOSURES[index](x_at, [a_lo, a_hi, b_lo, b_hi]))
    slack = 1e-9 * max(1.0, abs(value))
    assert lo - slack <= value <= hi + slack, (EXPRESSIONS[index], drawn, lo, value, hi)


def test_a_point_box_is_the_point():
    f = ENCLOSURES[0]
    lo, hi = (float(v) for v in f(0.7, [1.5, 1.5, -0.5, -0.5]))
    expected = float(EXPRESSIONS[0].xreplace({a: 1.5, b: -0.5, x: 0.7}))
    assert lo == pytest.approx(expected, rel=1e-14) and hi == pytest.approx(expected, rel=1e-14)


def test_a_reciprocal_of_an_interval_around_zero_is_unbounded():
    lo, hi = (float(v) for v in _enclosure(1 / b)(0.0, [0, 0, -1.0, 1.0]))
    assert lo == -float("inf") and hi == float("inf")


def test_an_unknown_without_a_rule_is_refused():
    with pytest.raises(UnsupportedExpressionError, match="no enclosure rule"):
        _enclosure(sp.gamma(a))
