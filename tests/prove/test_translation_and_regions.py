"""The sympy-to-z3 translator and the nonsmooth region split, without the full provers."""

from __future__ import annotations

import pytest
import sympy as sp
import z3

from dzsym import UnsupportedExpressionError, sat
from dzsym.prove.regions import split_blocks, split_regions
from dzsym.prove.to_z3 import Z3Translator

x, y = sp.symbols("x y", real=True)
eps = sp.Symbol("epsilon", positive=True)


def _z3_value(expr, point):
    translate = Z3Translator()
    term = translate(expr)
    substitutions = [(translate.variable(s), z3.RealVal(str(v))) for s, v in point.items()]
    value = z3.simplify(z3.substitute(term, *substitutions))
    return sp.Rational(str(value.as_fraction()))


@pytest.mark.parametrize(
    "expr",
    [
        x**3 - 2 * x * y + sp.Rational(1, 3),
        x / (1 + y**2),
        sp.Abs(x - y),
        sp.sign(x),
        sat(x / eps),
        sp.Min(x, y, 1),
        sp.Max(x, -y),
        sp.Heaviside(x),
        sp.Piecewise((x, x > 1), (y, x < -1), (0, True)),
        x * sp.Float(0.25),
    ],
)
@pytest.mark.parametrize("point", [{x: 2, y: -1, eps: 1}, {x: 0, y: 3, eps: 2}, {x: -3, y: 0, eps: 1}])
def test_translation_agrees_with_sympy(expr, point):
    assert _z3_value(expr, point) == sp.nsimplify(expr.subs(point))


@pytest.mark.parametrize("expr", [sp.sin(x), sp.exp(x), sp.sqrt(x), x**y])
def test_unsupported_nodes_are_named(expr):
    with pytest.raises(UnsupportedExpressionError, match="cannot translate"):
        Z3Translator()(expr)


def test_piecewise_without_otherwise_is_refused():
    with pytest.raises(UnsupportedExpressionError, match="otherwise"):
        Z3Translator()(sp.Piecewise((x, x > 0)))


def test_regions_cover_and_are_smooth():
    s = sp.Symbol("s", real=True)
    expr = (s - eps * sat(s / eps)) * sp.sign(y) + sp.Piecewise((x, x < 1), (0, True))
    regions = split_regions(expr)
    # Inside the boundary layer s_eps = 0 and sign(y) is not split further: 1*2 + 2*3*2 regions.
    assert len(regions) == 14
    for region in regions:
        assert not region.residual.has(sat, sp.sign, sp.Piecewise)
    # Every point lies in exactly one region, where the region's residual equals the expression.
    for point in ({s: 3, eps: 1, y: -2, x: 0}, {s: sp.Rational(1, 2), eps: 1, y: 0, x: 5}, {s: -1, eps: 1, y: 1, x: 1}):
        holding = [r for r in regions if all(bool(c.subs(point)) for c in r.conditions)]
        assert len(holding) == 1
        assert holding[0].residual.subs(point) == expr.subs(point)


def test_blocks_separate_independent_variables():
    a, b, c, s, e1, e2, e3 = sp.symbols("a b c s e1 e2 e3", real=True)
    residual = -(a**2 + b**2 + c**2 + e1**2 + e2**2 + e3**2) * s
    blocks = split_blocks(residual, [a <= 1, sp.Abs(b) <= c])
    variables = [set(map(str, blk.variables)) - {"s"} for blk in blocks]
    assert {"a"} in variables
    assert {"b", "c"} in variables  # linked by the hypothesis |b| <= c
