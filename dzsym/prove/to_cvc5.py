"""sympy to cvc5 translation: a sympy printer building terms of cvc5's pythonic API.

The second solver's own translation of the sympy expression (never of z3's terms), with the same
printer dispatch and the same table of nonsmooth semantics (:mod:`dzsym.model.semantics`) as
:mod:`dzsym.prove.to_z3`. cvc5 decides nonlinear real arithmetic with cylindrical algebraic
coverings, a procedure independent of z3's nlsat.
"""

from __future__ import annotations

import cvc5.pythonic as cvc5

from dzsym.prove.smt_printer import SMTPrinter

__all__ = ["CVC5Printer", "cvc5"]


class CVC5Printer(SMTPrinter):
    """Translate sympy expressions and relations to cvc5 terms over one shared symbol table."""

    backend = cvc5
    solver_name = "cvc5"
    printmethod = "_dzsym_cvc5"

    def __init__(self, settings=None, *, context=None):
        # A context (term manager) of its own: cvc5 keeps state per term manager (the skolems that
        # purify divisions), and a term manager shared with earlier claims was seen to make cvc5
        # answer "incomplete" where a fresh one proves.
        super().__init__(settings, context=context if context is not None else cvc5.Context())
