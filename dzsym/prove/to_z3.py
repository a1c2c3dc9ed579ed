"""sympy to z3 translation (nonlinear real arithmetic): a sympy printer building z3 terms.

:class:`Z3Printer` is an :class:`~dzsym.prove.smt_printer.SMTPrinter` over z3's Python API: each
sympy node type has a ``_print_<Class>`` method found along its class hierarchy, symbols are cached
by name and assumptions, nonsmooth nodes (Abs, sign, sat, Piecewise, Min, Max, Heaviside) become z3
``If`` terms with the semantics of :mod:`dzsym.model.semantics`. Anything else raises
:class:`~dzsym.errors.UnsupportedExpressionError` naming the node, never a silently wrong term.
"""

from __future__ import annotations

import z3

from dzsym.prove.smt_printer import SMTPrinter, to_fraction

__all__ = ["Z3Printer", "Z3Translator", "assumption_constraints", "z3_rational"]


def z3_rational(value) -> z3.ArithRef:
    """An exact z3 real for a sympy or Python number (a sympy Float read as written, see ``exact_float``)."""
    value = to_fraction(value)
    return z3.RealVal(value.numerator) / z3.RealVal(value.denominator) if value.denominator != 1 \
        else z3.RealVal(value.numerator)


class Z3Printer(SMTPrinter):
    """Translate sympy expressions and relations to z3 terms over one shared symbol table."""

    backend = z3
    solver_name = "z3"
    printmethod = "_dzsym_z3"


#: The former name, kept for callers.
Z3Translator = Z3Printer


def assumption_constraints(symbol, variable=None, printer: Z3Printer | None = None) -> list:
    """The sign facts a sympy symbol's assumptions state, as z3 constraints on ``variable``.

    ``variable`` defaults to the symbol's constant in ``printer`` (a fresh printer if none).
    """
    printer = printer or Z3Printer()
    if variable is not None:
        printer.symbols[symbol] = variable
    return printer.assumption_constraints(symbol)
