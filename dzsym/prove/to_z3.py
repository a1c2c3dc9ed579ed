"""sympy to z3 translation (nonlinear real arithmetic), in the manner of sympy's printers.

Each sympy node type maps to a method ``_z3_<ClassName>``, looked up along the class hierarchy
(``Printer`` dispatch); symbols are cached so one sympy symbol is one z3 constant. Nonsmooth
nodes (Abs, sign, sat, Piecewise, Min, Max, Heaviside) become z3 ``If`` terms. Anything else
raises :class:`~dzsym.errors.UnsupportedExpressionError` naming the node, never a silently
wrong term: transcendental functions in particular have no z3 counterpart here, so a derivation
must replace a known smooth function by a signal symbol for its value.
"""

from __future__ import annotations

from fractions import Fraction

import sympy as sp
import z3

from dzsym.errors import UnsupportedExpressionError
from dzsym.model.filtered_error import sat

__all__ = ["Z3Translator", "assumption_constraints", "z3_rational"]


def z3_rational(value) -> z3.ArithRef:
    """An exact z3 real for a sympy or Python number (floats are taken at their exact binary value)."""
    if isinstance(value, sp.Float):
        value = Fraction(float(value))
    elif isinstance(value, sp.Rational):
        value = Fraction(int(value.p), int(value.q))
    elif isinstance(value, float):
        value = Fraction(value)
    value = Fraction(value)
    return z3.RealVal(value.numerator) / z3.RealVal(value.denominator) if value.denominator != 1 \
        else z3.RealVal(value.numerator)


class Z3Translator:
    """Translate sympy expressions and relations to z3 terms over one shared symbol table."""

    def __init__(self):
        self.symbols: dict = {}

    def variable(self, symbol: sp.Symbol) -> z3.ArithRef:
        if symbol not in self.symbols:
            self.symbols[symbol] = z3.Real(str(symbol))
        return self.symbols[symbol]

    def __call__(self, expr):
        expr = sp.sympify(expr)
        for cls in type(expr).__mro__:
            method = getattr(self, f"_z3_{cls.__name__}", None)
            if method is not None:
                return method(expr)
        raise UnsupportedExpressionError(
            f"cannot translate {type(expr).__name__} ({expr}) to z3: supported are polynomial and rational "
            "arithmetic, Abs, sign, sat, Piecewise, Min, Max, Heaviside and relations"
        )

    # -- atoms -------------------------------------------------------------------------------
    def _z3_Symbol(self, expr):
        return self.variable(expr)

    def _z3_Rational(self, expr):
        return z3_rational(expr)

    def _z3_Float(self, expr):
        return z3_rational(expr)

    def _z3_BooleanTrue(self, expr):
        return z3.BoolVal(True)

    def _z3_BooleanFalse(self, expr):
        return z3.BoolVal(False)

    # -- arithmetic --------------------------------------------------------------------------
    def _z3_Add(self, expr):
        return z3.Sum([self(arg) for arg in expr.args])

    def _z3_Mul(self, expr):
        numerator, denominator = [], []
        for arg in expr.args:
            if isinstance(arg, sp.Pow) and arg.exp.is_Integer and arg.exp < 0:
                denominator.append(self._power(arg.base, -int(arg.exp)))
            else:
                numerator.append(self(arg))
        product = z3.Product(numerator) if numerator else z3.RealVal(1)
        return product / z3.Product(denominator) if denominator else product

    def _power(self, base, exponent: int):
        term = self(base)
        return z3.Product([term] * exponent) if exponent > 1 else term

    def _z3_Pow(self, expr):
        base, exponent = expr.args
        if exponent.is_Integer:
            k = int(exponent)
            if k == 0:
                return z3.RealVal(1)
            if k > 0:
                return self._power(base, k)
            return 1 / self._power(base, -k)
        raise UnsupportedExpressionError(
            f"cannot translate the power {expr} to z3: only integer exponents are supported"
        )

    # -- nonsmooth functions -----------------------------------------------------------------
    def _z3_Abs(self, expr):
        x = self(expr.args[0])
        return z3.If(x >= 0, x, -x)

    def _z3_sign(self, expr):
        x = self(expr.args[0])
        return z3.If(x > 0, z3.RealVal(1), z3.If(x < 0, z3.RealVal(-1), z3.RealVal(0)))

    def _z3_sat(self, expr):
        x = self(expr.args[0])
        return z3.If(x >= 1, z3.RealVal(1), z3.If(x <= -1, z3.RealVal(-1), x))

    def _z3_Heaviside(self, expr):
        x = self(expr.args[0])
        at_zero = self(expr.args[1]) if len(expr.args) > 1 else z3.RealVal(Fraction(1, 2))
        return z3.If(x > 0, z3.RealVal(1), z3.If(x < 0, z3.RealVal(0), at_zero))

    def _z3_Min(self, expr):
        terms = [self(arg) for arg in expr.args]
        result = terms[0]
        for term in terms[1:]:
            result = z3.If(term < result, term, result)
        return result

    def _z3_Max(self, expr):
        terms = [self(arg) for arg in expr.args]
        result = terms[0]
        for term in terms[1:]:
            result = z3.If(term > result, term, result)
        return result

    def _z3_Piecewise(self, expr):
        pieces = list(expr.args)
        if pieces[-1].cond != sp.true:
            raise UnsupportedExpressionError(
                f"Piecewise {expr} has no otherwise-branch: it is undefined somewhere, add (value, True)"
            )
        result = self(pieces[-1].expr)
        for piece in reversed(pieces[:-1]):
            result = z3.If(self(piece.cond), self(piece.expr), result)
        return result

    # -- relations and logic -----------------------------------------------------------------
    def _z3_StrictLessThan(self, expr):
        return self(expr.lhs) < self(expr.rhs)

    def _z3_LessThan(self, expr):
        return self(expr.lhs) <= self(expr.rhs)

    def _z3_StrictGreaterThan(self, expr):
        return self(expr.lhs) > self(expr.rhs)

    def _z3_GreaterThan(self, expr):
        return self(expr.lhs) >= self(expr.rhs)

    def _z3_Equality(self, expr):
        return self(expr.lhs) == self(expr.rhs)

    def _z3_Unequality(self, expr):
        return self(expr.lhs) != self(expr.rhs)

    def _z3_And(self, expr):
        return z3.And([self(arg) for arg in expr.args])

    def _z3_Or(self, expr):
        return z3.Or([self(arg) for arg in expr.args])

    def _z3_Not(self, expr):
        return z3.Not(self(expr.args[0]))


def assumption_constraints(symbol: sp.Symbol, variable) -> list:
    """The sign facts a sympy symbol's assumptions state, as z3 constraints."""
    facts = []
    if symbol.is_positive:
        facts.append(variable > 0)
    elif symbol.is_nonnegative:
        facts.append(variable >= 0)
    if symbol.is_negative:
        facts.append(variable < 0)
    elif symbol.is_nonpositive:
        facts.append(variable <= 0)
    if symbol.is_zero:
        facts.append(variable == 0)
    return facts


_ = sat  # sat is dispatched by class name; imported so the dependency is explicit
