"""Whether an expression is ``>= 0`` for every real value of its symbols (their sign assumptions kept):
a term of a Lyapunov candidate such as ``(g/l)(1 - cos x1)``, which is not a square.

Smooth applications are abstracted with their facts (:func:`dzsym.model.smooth.abstract`; here
``cos x1 <= 1``) and z3 is asked for a point where the expression is negative: ``unsat`` proves it
nonnegative. Any other answer (a point, a timeout, an expression z3 cannot take) is ``False``: not
shown, never assumed.
"""

from __future__ import annotations

import sympy as sp
import z3

from dzsym.errors import UnsupportedExpressionError
from dzsym.model.smooth import abstract
from dzsym.prove.to_z3 import Z3Printer

__all__ = ["provably_nonnegative"]


def provably_nonnegative(expr, *, timeout: float = 5.0) -> bool:
    """``True`` when z3 shows ``expr >= 0`` everywhere from the symbols' assumptions and the facts."""
    abstraction = abstract(sp.sympify(expr))
    (abstracted,) = abstraction.expressions
    printer = Z3Printer()
    solver = z3.SolverFor("QF_NRA")
    solver.set("timeout", max(1, int(timeout * 1000)))
    try:
        symbols = abstracted.free_symbols.union(*(f.relation.free_symbols for f in abstraction.facts))
        for symbol in sorted(symbols, key=str):
            solver.add(*printer.assumption_constraints(symbol))
        for fact in abstraction.facts:
            solver.add(printer(fact.relation))
        solver.add(printer(abstracted) < 0)
    except UnsupportedExpressionError:
        return False
    return solver.check() == z3.unsat
