"""A sympy printer that builds terms of an SMT solver's Python API (z3 or cvc5's pythonic API).

Notes
-----
Built like sympy's printers (``sympy/printing/printer.py``): :class:`SMTPrinter` subclasses
:class:`sympy.printing.printer.Printer`, whose ``_print`` walks each node's class hierarchy and
calls the first ``_print_<Class>`` method; every method recurses through ``self._print``; a node
without one reaches :meth:`SMTPrinter.emptyPrinter`, which raises
:class:`~dzsym.errors.UnsupportedExpressionError` naming it. The meaning of ``sat``, ``sign``,
``Heaviside`` and ``Abs`` comes from :mod:`dzsym.model.semantics`, the table every translator shares.

A subclass names the solver API in ``backend`` (a module with z3's names: ``Real``, ``RealVal``,
``If``, ``And``, ``Or``, ``Not``, ``BoolVal``, ``IsInt``): the z3
printer (:mod:`dzsym.prove.to_z3`) and the cvc5 printer (:mod:`dzsym.prove.to_cvc5`) translate the
sympy expression each on its own; neither ever sees the other's terms.

Symbols are cached by the sympy symbol itself, that is by its name *and* its assumptions: two
symbols named ``d`` with different assumptions are two solver constants (the second is named
``d|positive``), never one.
"""

from __future__ import annotations

import functools
import operator
from fractions import Fraction

import sympy as sp
from sympy.printing.printer import Printer

from dzsym.derive.derivation import exact_float
from dzsym.errors import UnsupportedExpressionError
from dzsym.model.semantics import SIGN_ASSUMPTIONS, ite_from_pieces, sign_assumptions

__all__ = ["SMTPrinter", "to_fraction"]


def to_fraction(value) -> Fraction:
    """An exact :class:`~fractions.Fraction` for a sympy or Python number (a float at its binary value)."""
    if isinstance(value, sp.Float):
        value = exact_float(value)
    if isinstance(value, sp.Rational):
        return Fraction(int(value.p), int(value.q))
    return Fraction(value)


class SMTPrinter(Printer):
    """sympy expressions and relations to an SMT solver's terms, over one symbol cache."""

    printmethod = "_dzsym_smt"
    #: The solver's pythonic API module; set by each subclass.
    backend = None
    #: A name for messages.
    solver_name = "SMT"

    def __init__(self, settings=None, *, context=None):
        super().__init__(settings)
        #: The solver API's context (``None``: its main one); solvers for these terms must use it too.
        self.context = context
        self.symbols: dict = {}
        self._names: set = set()

    def __call__(self, expr):
        return self._print(sp.sympify(expr))

    def doprint(self, expr):
        return self(expr)

    def emptyPrinter(self, expr):
        raise UnsupportedExpressionError(
            f"cannot translate {type(expr).__name__} ({expr}) to {self.solver_name}: supported are polynomial and "
            "rational arithmetic, Abs, sign, sat, Piecewise, Min, Max, Heaviside and relations; replace a known "
            "smooth function by a signal symbol for its value"
        )

    # -- numbers and symbols -------------------------------------------------------------------
    def number(self, value):
        value = to_fraction(value)
        if value.denominator == 1:
            return self.backend.RealVal(value.numerator, self.context)
        # Not the API's Q: cvc5's ignores its context argument.
        return self.backend.RealVal(f"{value.numerator}/{value.denominator}", self.context)

    def variable(self, symbol: sp.Symbol):
        """The solver constant of ``symbol`` (cached by name and assumptions)."""
        if symbol not in self.symbols:
            name = str(symbol)
            if name in self._names:
                name = f"{name}|{','.join(sign_assumptions(symbol)) or 'real'}"
                while name in self._names:
                    name += "'"
            self._names.add(name)
            self.symbols[symbol] = self.backend.Real(name, self.context)
        return self.symbols[symbol]

    def assumption_constraints(self, symbol) -> list:
        """The sign facts ``symbol``'s assumptions state, as constraints on its constant."""
        v, b = self.variable(symbol), self.backend
        table = {
            "zero": lambda: v == 0, "positive": lambda: v > 0, "negative": lambda: v < 0,
            "nonnegative": lambda: v >= 0, "nonpositive": lambda: v <= 0, "nonzero": lambda: v != 0,
            "integer": lambda: b.IsInt(v),
        }
        return [table[name]() for name in sign_assumptions(symbol) if name in SIGN_ASSUMPTIONS]

    def _print_Symbol(self, expr):
        return self.variable(expr)

    def _print_Rational(self, expr):
        return self.number(expr)

    def _print_Float(self, expr):
        return self.number(expr)

    def _print_BooleanTrue(self, expr):
        return self.backend.BoolVal(True, self.context)

    def _print_BooleanFalse(self, expr):
        return self.backend.BoolVal(False, self.context)

    # -- arithmetic ----------------------------------------------------------------------------
    @staticmethod
    def _product(terms):
        # Not the API's Product: cvc5's may build a constant in its main context, not the terms' own.
        return functools.reduce(operator.mul, terms)

    def _print_Add(self, expr):
        return functools.reduce(operator.add, [self._print(arg) for arg in expr.args])

    def _power(self, base, exponent: int):
        term = self._print(base)
        return self._product([term] * exponent) if exponent > 1 else term

    def _print_Mul(self, expr):
        numerator, denominator = [], []
        for arg in expr.args:
            if isinstance(arg, sp.Pow) and arg.exp.is_Integer and arg.exp < 0:
                denominator.append(self._power(arg.base, -int(arg.exp)))
            else:
                numerator.append(self._print(arg))
        product = self._product(numerator) if numerator else self.number(1)
        if not denominator:
            return product
        return product / self._product(denominator)

    def _print_Pow(self, expr):
        base, exponent = expr.args
        if exponent.is_Integer:
            k = int(exponent)
            if k == 0:
                return self.number(1)
            if k > 0:
                return self._power(base, k)
            return self.number(1) / self._power(base, -k)
        raise UnsupportedExpressionError(
            f"cannot translate the power {expr} to {self.solver_name}: only integer exponents are supported"
        )

    # -- nonsmooth functions (semantics from dzsym.model.semantics) -----------------------------
    def _ite(self, condition, then, otherwise):
        return self.backend.If(condition, then, otherwise)

    def _print_Abs(self, expr):
        return ite_from_pieces(expr, self._print, self._ite)

    def _print_sign(self, expr):
        return ite_from_pieces(expr, self._print, self._ite)

    def _print_sat(self, expr):
        return ite_from_pieces(expr, self._print, self._ite)

    def _print_Heaviside(self, expr):
        return ite_from_pieces(expr, self._print, self._ite)

    def _print_Min(self, expr):
        terms = [self._print(arg) for arg in expr.args]
        result = terms[0]
        for term in terms[1:]:
            result = self.backend.If(term < result, term, result)
        return result

    def _print_Max(self, expr):
        terms = [self._print(arg) for arg in expr.args]
        result = terms[0]
        for term in terms[1:]:
            result = self.backend.If(term > result, term, result)
        return result

    def _print_Piecewise(self, expr):
        pieces = list(expr.args)
        if pieces[-1].cond != sp.true:
            raise UnsupportedExpressionError(
                f"Piecewise {expr} has no otherwise-branch: it is undefined somewhere, add (value, True)"
            )
        result = self._print(pieces[-1].expr)
        for piece in reversed(pieces[:-1]):
            result = self.backend.If(self._print(piece.cond), self._print(piece.expr), result)
        return result

    # -- relations and logic -------------------------------------------------------------------
    def _print_StrictLessThan(self, expr):
        return self._print(expr.lhs) < self._print(expr.rhs)

    def _print_LessThan(self, expr):
        return self._print(expr.lhs) <= self._print(expr.rhs)

    def _print_StrictGreaterThan(self, expr):
        return self._print(expr.lhs) > self._print(expr.rhs)

    def _print_GreaterThan(self, expr):
        return self._print(expr.lhs) >= self._print(expr.rhs)

    def _print_Equality(self, expr):
        return self._print(expr.lhs) == self._print(expr.rhs)

    def _print_Unequality(self, expr):
        return self._print(expr.lhs) != self._print(expr.rhs)

    def _print_And(self, expr):
        return self.backend.And([self._print(arg) for arg in expr.args])

    def _print_Or(self, expr):
        return self.backend.Or([self._print(arg) for arg in expr.args])

    def _print_Not(self, expr):
        return self.backend.Not(self._print(expr.args[0]))
