"""One table of nonsmooth semantics: every translator gives the same values at the switches."""

from __future__ import annotations

import casadi
import pytest
import sympy as sp

from dzsym import sat
from dzsym.codegen.to_casadi import to_casadi
from dzsym.model import semantics
from dzsym.model.semantics import numeric_functions, pieces

x = sp.Symbol("x", real=True)
CASES = [(sp.sign(x), [-2, 0, 3]), (sp.Heaviside(x), [-1, 0, 1]), (sp.Heaviside(x, 0), [-1, 0, 1]),
         (sat(x), [-3, -1, 0, sp.Rational(1, 2), 1, 2]), (sp.Abs(x), [-2, 0, 2])]


@pytest.mark.parametrize("expr, values", CASES, ids=lambda c: str(c) if isinstance(c, sp.Basic) else "")
def test_pieces_casadi_and_numeric_agree_with_sympy(expr, values):
    X = casadi.SX.sym("x")
    f = casadi.Function("f", [X], [to_casadi(expr, {x: X})])
    numeric = numeric_functions()
    for value in values:
        expected = expr.subs(x, value)
        holding = [v.subs(x, value) for v, c in pieces(expr) if c.subs(x, value) == sp.true]
        assert holding == [expected]
        assert float(f(float(value))) == float(expected)
        name = type(expr).__name__
        args = [float(value)] + [float(a) for a in expr.args[1:]]
        assert numeric[name](*args) == float(expected)


def test_the_table_states_sympys_values():
    assert sp.sign(0) == semantics.SIGN_AT_ZERO
    assert sp.Heaviside(0) == semantics.HEAVISIDE_AT_ZERO
    assert sat(5) == semantics.SAT_LIMIT
