"""Translate sympy expressions into CasADi SX expressions.

The translator is built like sympy's printers (``sympy/printing/printer.py``): :meth:`CasadiTranslator.translate`
walks the class hierarchy of each node (its ``__mro__``) and calls the first ``_print_<Class>``
method it finds, always recursing through :meth:`CasadiTranslator.translate`; elementary functions
come from a table (:data:`FUNCTION_TABLE`); symbols are looked up in a cache that maps each sympy
``Symbol`` to the CasADi ``SX`` it stands for. A node the translator does not know raises
:class:`~dzsym.errors.UnsupportedExpressionError` naming its type and the expression: nothing is
ever translated silently into something else.

Notes
-----
Semantics that differ between sympy and C and how they are kept (the values at the switches,
``sign(0)``, ``Heaviside(0)`` and the ``sat`` limits, come from :mod:`dzsym.model.semantics`, the
table the provers use too):

* ``sign(0) = 0`` in both (CasADi's ``sign`` returns its argument when it is neither < 0 nor > 0,
  so ``sign(nan)`` is ``nan``).
* ``Heaviside(x, H0)``: 1 for x > 0, 0 for x < 0 and ``H0`` at 0 (sympy's default ``H0 = 1/2``);
  a symbolic or undefined ``H0`` (``Heaviside(x, nan)``) is translated as given.
* ``Piecewise((e1, c1), (e2, c2), ..., (en, cn))`` becomes
  ``if_else(c1, e1, if_else(c2, e2, ... if_else(cn, en, otherwise)))``: the first condition that
  holds wins, as in sympy. Without a final ``True`` branch sympy leaves the value undefined where
  no condition holds; that raises unless the translator is built with ``partial_piecewise="nan"``,
  which returns ``nan`` there.
* ``sat(c) = min(1, max(-1, c))`` becomes ``fmin(1, fmax(-1, c))``.
* The tuning error ``S - eps sat(S/eps)`` (any sum ``R + C sat(A)`` with ``R = -C A``) becomes
  ``-C (A - sat(A))``: equal, but exactly 0 inside the boundary layer, where the literal form
  leaves a rounding residue of either sign that ``sign(s_eps)`` would turn into +-1.
* Rational powers ``x**(p/q)`` become ``pow(x, p/q)``, ``nan`` for ``x < 0`` where sympy's
  principal root is complex; ``x**(1/2)`` is ``sqrt(x)``.

Examples
--------
>>> import casadi, sympy as sp
>>> x = sp.Symbol("x")
>>> X = casadi.SX.sym("x")
>>> f = casadi.Function("f", [X], [to_casadi(sp.Piecewise((x**2, x < 1), (sp.sin(x), True)), {x: X})])
>>> float(f(0.5)), float(f(2.0)) == math.sin(2.0)
(0.25, True)
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import casadi
import sympy as sp

from dzsym.errors import UnsupportedExpressionError
from dzsym.model.filtered_error import sat
from dzsym.model.semantics import HEAVISIDE_AT_ZERO, SAT_LIMIT, SIGN_AT_ZERO

__all__ = ["FUNCTION_TABLE", "CasadiTranslator", "symbol_cache", "to_casadi"]

#: sympy function class name -> the CasADi function applied to its (single) translated argument.
FUNCTION_TABLE = {
    "exp": casadi.exp,
    "log": casadi.log,
    "sin": casadi.sin,
    "cos": casadi.cos,
    "tan": casadi.tan,
    "asin": casadi.asin,
    "acos": casadi.acos,
    "atan": casadi.atan,
    "sinh": casadi.sinh,
    "cosh": casadi.cosh,
    "tanh": casadi.tanh,
    "asinh": casadi.asinh,
    "acosh": casadi.acosh,
    "atanh": casadi.atanh,
    "Abs": casadi.fabs,
    "sign": casadi.sign,
    "floor": casadi.floor,
    "ceiling": casadi.ceil,
    "erf": casadi.erf,
}

if float(casadi.sign(casadi.DM(0))) != float(SIGN_AT_ZERO):  # pragma: no cover - a CasADi change
    raise UnsupportedExpressionError(f"casadi.sign(0) is not sign(0) = {SIGN_AT_ZERO} of dzsym.model.semantics")

#: sympy relational operator -> the CasADi comparison.
_RELATIONS = {
    "<": lambda a, b: a < b,
    "<=": lambda a, b: a <= b,
    ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b,
    "==": lambda a, b: a == b,
    "!=": lambda a, b: a != b,
}

_PARTIAL_PIECEWISE_CHOICES = ("error", "nan")


def symbol_cache(symbols, sx) -> dict:
    """``{symbol: sx[i]}`` for the sympy ``symbols`` and an SX column ``sx`` of the same length.

    Raises
    ------
    UnsupportedExpressionError
        If the lengths differ.
    """
    symbols = tuple(symbols)
    if sx.numel() != len(symbols):
        raise UnsupportedExpressionError(
            f"symbol cache: {len(symbols)} sympy symbols {[str(s) for s in symbols]} for an SX of "
            f"{sx.numel()} entries"
        )
    return {symbol: sx[i] for i, symbol in enumerate(symbols)}


class CasadiTranslator:
    """A sympy -> CasADi SX translator with ``_print_<Class>`` dispatch and a symbol cache.

    Parameters
    ----------
    symbols : Mapping
        ``{sympy Symbol: casadi.SX}`` (scalar SX). Every free symbol of a translated expression
        must be a key.
    partial_piecewise : {"error", "nan"}, keyword-only
        What a ``Piecewise`` without a final ``True`` branch gives where no condition holds:
        ``"error"`` (default) refuses to translate it, ``"nan"`` returns ``nan`` there.

    Notes
    -----
    To support a new node type, add a ``_print_<ClassName>(self, expr)`` method (it is found along
    the node's class hierarchy) or, for a one-argument elementary function, an entry in
    :data:`FUNCTION_TABLE`.
    """

    def __init__(self, symbols: Mapping, *, partial_piecewise: str = "error"):
        if partial_piecewise not in _PARTIAL_PIECEWISE_CHOICES:
            raise UnsupportedExpressionError(
                f"partial_piecewise={partial_piecewise!r} must be one of {_PARTIAL_PIECEWISE_CHOICES}"
            )
        self.partial_piecewise = partial_piecewise
        self._symbols = dict(symbols)
        self._cache: dict = {}

    # -- driver ---------------------------------------------------------------------------------
    def translate(self, expr):
        """The CasADi SX of ``expr`` (a sympy expression, boolean, Matrix, or a Python number).

        Raises
        ------
        UnsupportedExpressionError
            For a node type, function or symbol the translator cannot represent faithfully.
        """
        if isinstance(expr, bool):
            return casadi.SX(1.0 if expr else 0.0)
        if isinstance(expr, int | float):
            return casadi.SX(float(expr))
        if not isinstance(expr, sp.Basic | sp.MatrixBase):
            raise UnsupportedExpressionError(
                f"cannot translate a {type(expr).__name__} ({expr!r}) to CasADi: expected a sympy expression"
            )
        cached = self._cache.get(expr) if isinstance(expr, sp.Basic) else None
        if cached is not None:
            return cached
        for cls in type(expr).__mro__:
            method = getattr(self, f"_print_{cls.__name__}", None)
            if method is not None:
                result = method(expr)
                if isinstance(expr, sp.Basic):
                    self._cache[expr] = result
                return result
        raise self._unsupported(expr)

    __call__ = translate

    def bind(self, expr, sx) -> None:
        """Translate every later occurrence of the sympy subexpression ``expr`` as the given ``sx``.

        The translator's cache is keyed by the sympy expression, so a subtree that appears several
        times becomes one shared SX node. ``bind`` seeds that cache with an SX built another way:
        :func:`dzsym.codegen.functions.loop_functions` binds the dead zone applied to the command,
        ``D(v(t, x, p))``, to ``D`` applied to the SX of ``v``, so the command is computed once
        instead of once in the condition and once in each branch of the ``Piecewise``.

        Parameters
        ----------
        expr : sympy.Basic
            The subexpression (matched structurally, as sympy compares expressions).
        sx : casadi.SX
            A scalar SX, equal to ``expr`` for all inputs: the caller vouches for that.

        Raises
        ------
        UnsupportedExpressionError
            If ``expr`` is not a sympy expression or ``sx`` is not a scalar SX.
        """
        if not isinstance(expr, sp.Basic):
            raise UnsupportedExpressionError(f"bind: expr={expr!r} must be a sympy expression")
        if not isinstance(sx, casadi.SX) or not sx.is_scalar():
            raise UnsupportedExpressionError(f"bind: sx={sx!r} for {expr} must be a scalar casadi.SX")
        self._cache[expr] = sx

    def _unsupported(self, expr, reason: str = "") -> UnsupportedExpressionError:
        detail = f": {reason}" if reason else ""
        return UnsupportedExpressionError(
            f"cannot translate {type(expr).__name__} node {expr} to CasADi{detail}. Supported: Add, Mul, Pow, "
            f"numbers, pi, E, {', '.join(sorted(FUNCTION_TABLE))}, Min, Max, Piecewise, Heaviside, sat, "
            "relations, And/Or/Not, Matrix (add a _print_<Class> method to CasadiTranslator to extend it)"
        )

    # -- atoms ----------------------------------------------------------------------------------
    def _print_Symbol(self, expr):
        try:
            return self._symbols[expr]
        except KeyError:
            known = sorted(str(s) for s in self._symbols)
            raise UnsupportedExpressionError(
                f"symbol {expr} (assumptions {expr.assumptions0}) has no CasADi counterpart in the symbol "
                f"cache; known symbols: {known}"
            ) from None

    def _print_Rational(self, expr):  # Integer, Half, One, Zero, NegativeOne ... too
        return casadi.SX(float(expr))

    def _print_Float(self, expr):
        return casadi.SX(float(expr))

    def _print_Pi(self, expr):
        return casadi.SX(math.pi)

    def _print_Exp1(self, expr):
        return casadi.SX(math.e)

    def _print_Infinity(self, expr):
        return casadi.SX(math.inf)

    def _print_NegativeInfinity(self, expr):
        return casadi.SX(-math.inf)

    def _print_NaN(self, expr):
        return casadi.SX(math.nan)

    def _print_BooleanTrue(self, expr):
        return casadi.SX(1.0)

    def _print_BooleanFalse(self, expr):
        return casadi.SX(0.0)

    # -- arithmetic -----------------------------------------------------------------------------
    def _print_Add(self, expr):
        tuning_error = self._stable_tuning_error(expr)
        if tuning_error is not None:
            return tuning_error
        terms = [self.translate(a) for a in expr.args]
        total = terms[0]
        for term in terms[1:]:
            total = total + term
        return total

    def _stable_tuning_error(self, expr):
        """``S - eps sat(S/eps)`` as ``eps (A - sat(A))`` with ``A = S/eps``, or None if ``expr`` is not one.

        The two are equal, but only the second is exactly 0 in floating point inside the boundary
        layer (``sat(A)`` is then ``A`` itself, and ``A - A = 0``): the first cancels ``S`` against a
        rounded ``eps (S/eps)`` and leaves ~1e-18, which ``sign(s_eps)`` turns into +-1.
        """
        for term in expr.args:
            if not term.is_Mul:
                continue
            saturations = [f for f in term.args if isinstance(f, sat)]
            if len(saturations) != 1:
                continue
            (saturation,) = saturations
            coefficient = term / saturation
            rest = sp.Add(*[a for a in expr.args if a is not term])
            if sp.expand(rest + coefficient * saturation.args[0]) != 0:
                continue
            argument = self.translate(saturation.args[0])
            return self.translate(-coefficient) * (argument - self.translate(saturation))
        return None

    def _print_Mul(self, expr):
        factors = [self.translate(a) for a in expr.args]
        product = factors[0]
        for factor in factors[1:]:
            product = product * factor
        return product

    def _print_Pow(self, expr):
        base, exponent = expr.args
        b = self.translate(base)
        if exponent == sp.S.Half:
            return casadi.sqrt(b)
        if exponent == -sp.S.Half:
            return 1 / casadi.sqrt(b)
        if exponent == sp.S.NegativeOne:
            return 1 / b
        if exponent.is_Integer:
            if exponent < 0:
                return 1 / casadi.constpow(b, casadi.SX(float(-exponent)))
            return casadi.constpow(b, casadi.SX(float(exponent)))
        if exponent.is_Rational:
            return casadi.constpow(b, casadi.SX(float(exponent)))
        return casadi.power(b, self.translate(exponent))

    # -- functions ------------------------------------------------------------------------------
    def _print_Function(self, expr):
        name = type(expr).__name__
        function = FUNCTION_TABLE.get(name)
        if function is None:
            raise self._unsupported(expr, f"function {name!r} is not in FUNCTION_TABLE")
        if len(expr.args) != 1:
            raise self._unsupported(expr, f"{name} with {len(expr.args)} arguments")
        return function(self.translate(expr.args[0]))

    def _print_atan2(self, expr):
        y, x = expr.args
        return casadi.atan2(self.translate(y), self.translate(x))

    def _print_sat(self, expr):
        limit = float(SAT_LIMIT)  # the shared semantics table (dzsym.model.semantics)
        return casadi.fmin(limit, casadi.fmax(-limit, self.translate(expr.args[0])))

    def _print_Heaviside(self, expr):
        x = self.translate(expr.args[0])
        at_zero = self.translate(expr.args[1]) if len(expr.args) > 1 else casadi.SX(float(HEAVISIDE_AT_ZERO))
        return casadi.if_else(x > 0, 1, casadi.if_else(x < 0, 0, at_zero))

    def _print_Min(self, expr):
        args = [self.translate(a) for a in expr.args]
        result = args[0]
        for arg in args[1:]:
            result = casadi.fmin(result, arg)
        return result

    def _print_Max(self, expr):
        args = [self.translate(a) for a in expr.args]
        result = args[0]
        for arg in args[1:]:
            result = casadi.fmax(result, arg)
        return result

    def _print_Piecewise(self, expr):
        pieces = list(expr.args)
        last_value, last_condition = pieces[-1]
        if last_condition == sp.true:
            result = self.translate(last_value)
            pieces = pieces[:-1]
        elif self.partial_piecewise == "nan":
            result = casadi.SX(math.nan)
        else:
            raise self._unsupported(
                expr,
                "it has no (value, True) branch, so it is undefined where no condition holds; add one, or "
                "build CasadiTranslator(..., partial_piecewise='nan') to return nan there",
            )
        for value, condition in reversed(pieces):
            result = casadi.if_else(self.translate(condition), self.translate(value), result)
        return result

    # -- logic ----------------------------------------------------------------------------------
    def _print_Relational(self, expr):
        compare = _RELATIONS.get(expr.rel_op)
        if compare is None:
            raise self._unsupported(expr, f"relation {expr.rel_op!r}")
        return compare(self.translate(expr.lhs), self.translate(expr.rhs))

    def _print_And(self, expr):
        args = [self.translate(a) for a in expr.args]
        result = args[0]
        for arg in args[1:]:
            result = casadi.logic_and(result, arg)
        return result

    def _print_Or(self, expr):
        args = [self.translate(a) for a in expr.args]
        result = args[0]
        for arg in args[1:]:
            result = casadi.logic_or(result, arg)
        return result

    def _print_Not(self, expr):
        return casadi.logic_not(self.translate(expr.args[0]))

    # -- containers -----------------------------------------------------------------------------
    def _print_MatrixBase(self, expr):
        rows, cols = expr.shape
        result = casadi.SX(rows, cols)
        for i in range(rows):
            for j in range(cols):
                result[i, j] = self.translate(expr[i, j])
        return result


def to_casadi(expr, symbols: Mapping, *, partial_piecewise: str = "error"):
    """Translate one sympy expression (or Matrix, or sequence of them) into CasADi SX.

    Parameters
    ----------
    expr : Expr, Matrix or sequence of Expr
        A sequence is translated entry by entry and stacked into a column.
    symbols : Mapping
        ``{sympy Symbol: casadi.SX}``, see :func:`symbol_cache`.
    partial_piecewise : {"error", "nan"}, keyword-only
        See :class:`CasadiTranslator`.

    Returns
    -------
    casadi.SX

    Raises
    ------
    UnsupportedExpressionError
        For a construct the translator cannot represent faithfully.
    """
    translator = CasadiTranslator(symbols, partial_piecewise=partial_piecewise)
    if isinstance(expr, list | tuple):
        if not expr:
            return casadi.SX(0, 1)
        return casadi.vertcat(*[translator.translate(e) for e in expr])
    return translator.translate(expr)
