"""Interval arithmetic of sympy expressions in CasADi: the range of an expression over a box of unknowns.

:class:`IntervalTranslator` turns a sympy expression into two CasADi SX, ``(lo, hi)``, with
``lo <= expr <= hi`` for every value of the unknown symbols in their intervals (themselves SX, so a
box may come from a Function's inputs). A subexpression free of unknowns is translated as a point
by :class:`~dzsym.codegen.to_casadi.CasadiTranslator` (exactly as the generated laws compute it);
only the nodes that hold an unknown follow the rules of interval arithmetic (Moore's):

* sums add the ends, products take the extremes of the four end products;
* an integer power is monotone or (even power of an interval around 0) bounded below by 0; a
  negative power of an interval that contains 0 is unbounded; a rational power reads a base >= 0;
* ``Abs``, ``Min``, ``Max`` and the monotone functions (``exp``, ``log``, ``tanh``, ``atan``,
  ``asinh``, ``sat``, ``sign``, ``Heaviside``) map the ends; ``sin`` and ``cos`` of an uncertain
  argument lie in ``[-1, 1]``;
* a ``Piecewise`` takes the hull of every branch that may be the first to hold: a relation between
  intervals may hold where their ranges overlap and must hold where they do not.

The result encloses the range but may be wider (an unknown read twice is treated as two independent
ones): sound, not tight. Every rule is applied in the arithmetic of the generated C (no directed
rounding), so an enclosure is exact up to the rounding of its few operations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import casadi
import sympy as sp

from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.errors import UnsupportedExpressionError
from dzsym.model.filtered_error import sat

__all__ = ["IntervalTranslator"]

_INCREASING = {"exp": casadi.exp, "log": casadi.log, "tanh": casadi.tanh, "atan": casadi.atan,
               "asinh": casadi.asinh, "sign": casadi.sign}
_BOUNDED = ("sin", "cos")
_INF = math.inf


def _hull_min(values):
    result = values[0]
    for value in values[1:]:
        result = casadi.fmin(result, value)
    return result


def _hull_max(values):
    result = values[0]
    for value in values[1:]:
        result = casadi.fmax(result, value)
    return result


class IntervalTranslator:
    """``translate(expr) -> (lo, hi)``: an enclosure of ``expr`` over the unknowns' intervals (see the module).

    Parameters
    ----------
    points : Mapping
        ``{sympy Symbol: casadi.SX}`` for the symbols known at run time.
    intervals : Mapping
        ``{sympy Symbol: (lo SX, hi SX)}`` for the unknown ones (finite ends, ``lo <= hi``).
    """

    def __init__(self, points: Mapping, intervals: Mapping):
        self.unknown = frozenset(intervals)
        self.points = CasadiTranslator(points)
        self._intervals = dict(intervals)
        self._cache: dict = {}

    def translate(self, expr):
        expr = sp.sympify(expr)
        if not (expr.free_symbols & self.unknown):
            value = self.points.translate(expr)
            return value, value
        hit = self._cache.get(expr)
        if hit is not None:
            return hit
        if isinstance(expr, sp.Symbol):
            result = self._intervals[expr]
        elif isinstance(expr, sp.Add):
            parts = [self.translate(a) for a in expr.args]
            result = (sum((p[0] for p in parts[1:]), parts[0][0]), sum((p[1] for p in parts[1:]), parts[0][1]))
        elif isinstance(expr, sp.Mul):
            result = self.translate(expr.args[0])
            for factor in expr.args[1:]:
                result = self._product(result, self.translate(factor))
        elif isinstance(expr, sp.Pow):
            result = self._power(expr)
        elif isinstance(expr, sp.Abs):
            lo, hi = self.translate(expr.args[0])
            result = (casadi.if_else(lo >= 0, lo, casadi.if_else(hi <= 0, -hi, 0)), casadi.fmax(-lo, hi))
        elif isinstance(expr, sp.Max | sp.Min):
            parts = [self.translate(a) for a in expr.args]
            pick = _hull_max if isinstance(expr, sp.Max) else _hull_min
            result = (pick([p[0] for p in parts]), pick([p[1] for p in parts]))
        elif isinstance(expr, sat):
            lo, hi = self.translate(expr.args[0])
            result = (casadi.fmin(1, casadi.fmax(-1, lo)), casadi.fmin(1, casadi.fmax(-1, hi)))
        elif isinstance(expr, sp.Heaviside):
            lo, hi = self.translate(expr.args[0])
            result = (casadi.if_else(lo > 0, 1, 0), casadi.if_else(hi < 0, 0, 1))
        elif isinstance(expr, sp.Piecewise):
            result = self._piecewise(expr)
        elif isinstance(expr, sp.Function) and type(expr).__name__ in _INCREASING and len(expr.args) == 1:
            lo, hi = self.translate(expr.args[0])
            function = _INCREASING[type(expr).__name__]
            result = (function(lo), function(hi))
        elif isinstance(expr, sp.Function) and type(expr).__name__ in _BOUNDED:
            result = (casadi.SX(-1.0), casadi.SX(1.0))
        else:
            raise UnsupportedExpressionError(f"interval arithmetic: {type(expr).__name__} node {expr} of an unknown "
                                             f"({', '.join(sorted(map(str, expr.free_symbols & self.unknown)))}) "
                                             "has no enclosure rule")
        self._cache[expr] = result
        return result

    __call__ = translate

    @staticmethod
    def _product(a, b):
        ends = [a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]]
        return _hull_min(ends), _hull_max(ends)

    def _power(self, expr):
        base, exponent = expr.args
        if exponent.free_symbols & self.unknown or not exponent.is_Rational:
            raise UnsupportedExpressionError(f"interval arithmetic: the power {expr} has an exponent that is not a "
                                             "fixed rational number")
        lo, hi = self.translate(base)
        if exponent.is_Integer:
            n = int(exponent)
            if n < 0:
                lo, hi = self._reciprocal(lo, hi)
                n = -n
            if n == 1:
                return lo, hi
            p_lo, p_hi = casadi.power(lo, n), casadi.power(hi, n)
            if n % 2:
                return p_lo, p_hi
            return (casadi.if_else(lo >= 0, p_lo, casadi.if_else(hi <= 0, p_hi, 0)), casadi.fmax(p_lo, p_hi))
        e = float(exponent)
        lo = casadi.fmax(lo, 0)  # a rational power reads a base >= 0 (sympy's principal root there)
        if e > 0:
            return casadi.power(lo, e), casadi.power(hi, e)
        hi_e = casadi.if_else(lo > 0, casadi.power(lo, e), _INF)
        return casadi.power(hi, e), hi_e

    @staticmethod
    def _reciprocal(lo, hi):
        apart = casadi.logic_or(lo > 0, hi < 0)
        return casadi.if_else(apart, 1 / hi, -_INF), casadi.if_else(apart, 1 / lo, _INF)

    def _condition(self, condition):
        """``(may, must)``: 1 where ``condition`` may hold (must hold) for some (every) value in the box."""
        if condition == sp.true:
            return casadi.SX(1), casadi.SX(1)
        if condition == sp.false:
            return casadi.SX(0), casadi.SX(0)
        if isinstance(condition, sp.And | sp.Or):
            parts = [self._condition(c) for c in condition.args]
            join = casadi.logic_and if isinstance(condition, sp.And) else casadi.logic_or
            may, must = parts[0]
            for other_may, other_must in parts[1:]:
                may, must = join(may, other_may), join(must, other_must)
            return may, must
        if isinstance(condition, sp.Not):
            may, must = self._condition(condition.args[0])
            return casadi.logic_not(must), casadi.logic_not(may)
        if isinstance(condition, sp.core.relational.Relational) and condition.rel_op in ("<", "<=", ">", ">="):
            small, large = (condition.lhs, condition.rhs) if condition.rel_op in ("<", "<=") else (condition.rhs,
                                                                                                  condition.lhs)
            (a_lo, a_hi), (b_lo, b_hi) = self.translate(small), self.translate(large)
            if condition.rel_op in ("<=", ">="):
                return a_lo <= b_hi, a_hi <= b_lo
            return a_lo < b_hi, a_hi < b_lo
        raise UnsupportedExpressionError(f"interval arithmetic: the condition {condition} has no enclosure rule")

    def _piecewise(self, expr):
        los, his = [], []
        earlier_must = casadi.SX(0)
        for value, condition in expr.args:
            may, must = self._condition(condition)
            reachable = casadi.logic_and(may, casadi.logic_not(earlier_must))
            lo, hi = self.translate(value)
            los.append(casadi.if_else(reachable, lo, _INF))
            his.append(casadi.if_else(reachable, hi, -_INF))
            earlier_must = casadi.logic_or(earlier_must, must)
        return _hull_min(los), _hull_max(his)
