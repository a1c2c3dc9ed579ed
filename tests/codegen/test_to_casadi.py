"""Unit tests of the sympy -> CasADi translator: every construct, and the refusals."""

from __future__ import annotations

import math

import casadi
import pytest
import sympy as sp

from dzsym.codegen.to_casadi import FUNCTION_TABLE, CasadiTranslator, symbol_cache, to_casadi
from dzsym.errors import DzsymError, UnsupportedExpressionError
from dzsym.model.filtered_error import sat

x, y, z = sp.symbols("x y z", real=True)
SYMBOLS = (x, y, z)


def evaluate(expr, *values, partial_piecewise="error"):
    """Translate ``expr`` in (x, y, z), build a Function and evaluate it at ``values``."""
    X = casadi.SX.sym("X", 3)
    translated = to_casadi(expr, symbol_cache(SYMBOLS, X), partial_piecewise=partial_piecewise)
    padded = list(values) + [0.0] * (3 - len(values))
    return casadi.Function("f", [X], [translated])(padded).full()


def scalar(expr, *values, **options):
    return float(evaluate(expr, *values, **options)[0, 0])


def reference(expr, *values):
    return float(expr.subs(dict(zip(SYMBOLS, map(sp.Float, values)))).evalf(30))


@pytest.mark.parametrize(
    "expr, point",
    [
        (x + y + 3, (1.5, -2.25)),
        (x * y * z, (1.5, -2.0, 0.75)),
        (x - 2 * y, (0.3, 0.7)),
        (x**2, (-1.7,)),
        (x**3, (-1.7,)),
        (x**-2, (0.4,)),
        (x**-3, (-0.4,)),
        (x ** sp.Rational(1, 3), (2.7,)),
        (x ** sp.Rational(-3, 2), (2.7,)),
        (sp.sqrt(x), (2.0,)),
        (1 / sp.sqrt(x), (2.0,)),
        (1 / x, (-8.0,)),
        (x**y, (1.3, 2.7)),
        (sp.Rational(3, 7) * x, (1.0,)),
        (sp.Float("0.1") + x, (0.2,)),
        (sp.pi * x, (1.0,)),
        (sp.E * x, (1.0,)),
        (sp.exp(x), (0.7,)),
        (sp.log(x), (0.7,)),
        (sp.log(x, 10), (1000.0,)),
        (sp.sin(x) + sp.cos(y) + sp.tan(z), (0.3, 0.4, 0.5)),
        (sp.asin(x) + sp.acos(y) + sp.atan(z), (0.3, 0.4, 5.0)),
        (sp.sinh(x) + sp.cosh(y) + sp.tanh(z), (0.3, -0.4, 0.5)),
        (sp.asinh(x) + sp.acosh(y) + sp.atanh(z), (0.3, 1.4, 0.5)),
        (sp.atan2(y, x), (-1.0, -1.0)),
        (sp.Abs(x), (-3.5,)),
        (sp.floor(x) + sp.ceiling(y), (-1.5, 1.5)),
        (sp.Min(x, y, z), (0.3, -0.2, 0.1)),
        (sp.Max(x, y, z), (0.3, -0.2, 0.1)),
    ],
)
def test_arithmetic_and_functions_match_sympy(expr, point):
    assert scalar(expr, *point) == pytest.approx(reference(expr, *point), rel=1e-14, abs=1e-15)


@pytest.mark.parametrize("value, expected", [(-2.5, -1.0), (0.0, 0.0), (1e-300, 1.0), (3.0, 1.0)])
def test_sign_is_zero_at_zero_like_sympy(value, expected):
    assert scalar(sp.sign(x), value) == expected == float(sp.sign(sp.Float(value)))


@pytest.mark.parametrize("value, expected", [(-1.0, 0.0), (0.0, 0.5), (2.0, 1.0)])
def test_heaviside_takes_sympys_half_at_zero(value, expected):
    assert scalar(sp.Heaviside(x), value) == expected == float(sp.Heaviside(sp.Float(value)))


def test_heaviside_keeps_an_explicit_value_at_zero():
    assert scalar(sp.Heaviside(x, 1), 0.0) == 1.0
    assert scalar(sp.Heaviside(x, 0), 0.0) == 0.0
    assert scalar(sp.Heaviside(x, y), 0.0, 0.25) == 0.25


@pytest.mark.parametrize("value, expected", [(-7.0, -1.0), (-1.0, -1.0), (-0.25, -0.25), (0.5, 0.5), (1.0, 1.0),
                                             (9.0, 1.0)])
def test_sat_clips_to_the_unit_interval(value, expected):
    assert scalar(sat(x / y), value, 1.0) == expected


def test_piecewise_keeps_piece_order_first_true_condition_wins():
    overlapping = sp.Piecewise((1, x > 0), (2, x > -1), (3, True))
    assert [scalar(overlapping, v) for v in (0.5, -0.5, -2.0)] == [1.0, 2.0, 3.0]
    # x > 0 is listed second: the first condition, x > 1, must win for x = 2.
    reordered = sp.Piecewise((10, x > 1), (20, x > 0), (30, True))
    assert [scalar(reordered, v) for v in (2.0, 0.5, -1.0)] == [10.0, 20.0, 30.0]


def test_piecewise_boundary_follows_the_relation_strictness():
    closed = sp.Piecewise((x - 1, x >= 1), (0, True))
    opened = sp.Piecewise((5, x > 1), (7, True))
    assert scalar(closed, 1.0) == 0.0
    assert scalar(opened, 1.0) == 7.0


def test_piecewise_without_true_branch_is_refused_and_names_the_option():
    partial = sp.Piecewise((x, x > 0), (-x, x < -1))
    with pytest.raises(UnsupportedExpressionError, match="partial_piecewise='nan'") as raised:
        evaluate(partial, 1.0)
    assert "Piecewise" in str(raised.value)


def test_piecewise_without_true_branch_gives_nan_where_undefined_when_allowed():
    partial = sp.Piecewise((x, x > 0), (-x, x < -1))
    assert scalar(partial, 2.0, partial_piecewise="nan") == 2.0
    assert scalar(partial, -3.0, partial_piecewise="nan") == 3.0
    assert math.isnan(scalar(partial, -0.5, partial_piecewise="nan"))


def test_piecewise_unselected_infinite_branch_does_not_leak():
    guarded = sp.Piecewise((1 / x, sp.Ne(x, 0)), (0, True))
    assert scalar(guarded, 0.0) == 0.0
    assert scalar(guarded, 4.0) == 0.25


@pytest.mark.parametrize(
    "relation, point, expected",
    [
        (x < y, (1.0, 2.0), 1.0), (x < y, (2.0, 2.0), 0.0),
        (x <= y, (2.0, 2.0), 1.0), (x > y, (2.0, 2.0), 0.0),
        (x >= y, (2.0, 2.0), 1.0), (sp.Eq(x, y), (2.0, 2.0), 1.0), (sp.Ne(x, y), (2.0, 2.0), 0.0),
        (sp.And(x > 0, y > 0), (1.0, -1.0), 0.0), (sp.And(x > 0, y > 0, z > 0), (1.0, 1.0, 1.0), 1.0),
        (sp.Or(x > 0, y > 0), (1.0, -1.0), 1.0), (sp.Or(x > 0, y > 0), (-1.0, -1.0), 0.0),
        (sp.Not(x > 0), (1.0,), 0.0),
    ],
)
def test_relations_and_boolean_logic(relation, point, expected):
    assert scalar(relation, *point) == expected


def test_boolean_constants_and_infinities():
    assert scalar(sp.Piecewise((x, sp.false), (y, sp.true)), 1.0, 2.0) == 2.0
    assert scalar(sp.Min(x, sp.oo), 3.0) == 3.0
    assert scalar(sp.Max(x, -sp.oo), -3.0) == -3.0


def test_matrix_keeps_its_shape_and_entries():
    matrix = sp.Matrix([[x, y**2], [sp.Integer(1), sp.sin(z)]])
    value = evaluate(matrix, 1.0, 3.0, 0.5)
    assert value.shape == (2, 2)
    assert value.tolist() == [[1.0, 9.0], [1.0, math.sin(0.5)]]


def test_a_sequence_becomes_a_column():
    assert evaluate([x, 2 * y, z], 1.0, 2.0, 3.0).ravel().tolist() == [1.0, 4.0, 3.0]


def test_python_numbers_and_booleans_are_accepted():
    translator = CasadiTranslator({})
    assert float(translator.translate(2)) == 2.0
    assert float(translator.translate(True)) == 1.0


def test_repeated_subexpressions_are_translated_once():
    translator = CasadiTranslator({x: casadi.SX.sym("X")})
    first = translator.translate(sp.sin(x))
    translator.translate(sp.sin(x) ** 2 + sp.cos(sp.sin(x)))
    assert translator.translate(sp.sin(x)) is first


@pytest.mark.parametrize(
    "expr, node",
    [
        (sp.gamma(x), "gamma"),
        (sp.besselj(0, x), "besselj"),
        (sp.Function("f")(x), "f"),
        (sp.Integral(x, (x, 0, 1)), "Integral"),
        (sp.Derivative(sp.Function("g")(x), x), "Derivative"),
        (sp.I * x, "ImaginaryUnit"),
        (sp.zoo * x, "ComplexInfinity"),
        (sp.re(sp.Symbol("c")), "re"),
    ],
)
def test_unsupported_node_raises_naming_type_and_expression(expr, node):
    with pytest.raises(UnsupportedExpressionError) as raised:
        evaluate(expr, 1.0)
    message = str(raised.value)
    assert node in message
    assert isinstance(raised.value, DzsymError) and isinstance(raised.value, TypeError)


def test_unknown_symbol_is_refused_naming_it_and_the_known_ones():
    stray = sp.Symbol("w_stray")
    with pytest.raises(UnsupportedExpressionError, match="w_stray") as raised:
        evaluate(x + stray, 1.0)
    assert "'x'" in str(raised.value)


def test_non_sympy_objects_are_refused():
    with pytest.raises(UnsupportedExpressionError, match="str"):
        CasadiTranslator({}).translate("x + 1")


def test_bad_option_and_bad_symbol_cache_are_refused():
    with pytest.raises(UnsupportedExpressionError, match="partial_piecewise='zero'"):
        CasadiTranslator({}, partial_piecewise="zero")
    with pytest.raises(UnsupportedExpressionError, match="3 sympy symbols"):
        symbol_cache(SYMBOLS, casadi.SX.sym("X", 2))


def test_every_table_function_is_a_casadi_callable():
    X = casadi.SX.sym("X")
    for name, function in FUNCTION_TABLE.items():
        assert isinstance(function(X), casadi.SX), name


def test_bundled_loops_use_only_supported_nodes(closed_loops):
    for loop in closed_loops.values():
        symbols = {loop.time: casadi.SX.sym("t")}
        symbols.update({s: casadi.SX.sym(str(s)) for s in (*loop.states, *loop.parameters, loop.command)})
        translator = CasadiTranslator(symbols)
        for expr in (*loop.rhs, *loop.outputs.values(), loop.dead_zone):
            assert isinstance(translator.translate(expr), casadi.SX)


def test_tuning_error_is_exactly_zero_inside_the_boundary_layer():
    s, eps = sp.Symbol("s", real=True), sp.Symbol("epsilon", positive=True)
    S, E = casadi.SX.sym("s"), casadi.SX.sym("eps")
    s_eps = s - eps * sat(s / eps)
    f = casadi.Function("f", [S, E], [to_casadi(s_eps, {s: S, eps: E}), to_casadi(sp.sign(s_eps), {s: S, eps: E})])
    inside = [k * 1e-3 / 7 for k in range(-69, 70)]
    # The literal s - eps*(s/eps) leaves a residue for some of these; the translation must not.
    assert any(v - 0.01 * (v / 0.01) != 0 for v in inside)
    for value in inside:
        tuning, signum = (float(a) for a in f(value, 0.01))
        assert tuning == 0.0 and signum == 0.0, value
    for value, expected in ((0.25, 0.24), (-0.25, -0.24)):
        assert float(f(value, 0.01)[0]) == pytest.approx(expected, rel=1e-15)
