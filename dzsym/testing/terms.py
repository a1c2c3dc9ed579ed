"""The nonnegative terms of a loop's Lyapunov function ``V``: what its level sets bound.

``V`` is a sum of nonnegative terms (``s_eps^2/(2 b m)``, ``|thetahat - theta|^2/(2 gamma)`` ...), so
``V(t) <= V(0)`` bounds each of them; :func:`lyapunov_terms` reads them off the loop's ``V`` output for
the level-set checks along samples (:mod:`dzsym.testing.properties`) and at every accepted step
(:mod:`dzsym.testing.running`).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.errors import ModelError
from dzsym.prove.nonnegative import provably_nonnegative

__all__ = ["LyapunovTerm", "lyapunov_terms"]


@dataclass(frozen=True)
class LyapunovTerm:
    """One nonnegative term of ``V``: ``coefficient * base^2``, or ``coefficient * core`` with ``core``
    provably ``>= 0`` (an energy ``(g/l)(1 - cos x1)``; then ``base`` is ``None``).

    ``label`` names it after the loop output it squares (``s_eps``, ``Ztilde_1``) or the states it
    involves (``thetahat_1, thetahat_2, thetahat_3``).
    """

    label: str
    expression: sp.Expr
    base: sp.Expr | None = None
    coefficient: sp.Expr | None = None
    core: sp.Expr | None = None


def _split_sum(expr) -> list:
    """The summands of ``expr``, splitting ``c * (a + b)`` with ``c`` free of states into ``c a + c b``;
    a sum with a number among its terms (``1 - cos x1``) is one term, nonnegative only as a whole."""
    expr = sp.sympify(expr)
    if expr.is_Add:
        return [t for arg in expr.args for t in _split_sum(arg)]
    if expr.is_Mul:
        sums = [f for f in expr.args if f.is_Add and not any(a.is_number for a in f.args)]
        if len(sums) == 1:
            rest = sp.Mul(*[f for f in expr.args if f is not sums[0]])
            return [t for arg in sums[0].args for t in _split_sum(rest * arg)]
    return [expr]


def _square(term):
    """``(coefficient, base)`` when ``term = coefficient * base^2`` with one squared factor, else None."""
    factors = sp.Mul.make_args(term)
    squares = [f for f in factors if f.is_Pow and f.exp == 2]
    if len(squares) != 1:
        return None
    coefficient = sp.Mul(*[f for f in factors if f is not squares[0]])
    return coefficient, squares[0].base


def lyapunov_terms(loop) -> tuple:
    """The nonnegative terms of the loop's ``V`` output, each a :class:`LyapunovTerm`.

    ``V`` is split as a sum (a common factor distributes over its parenthesised sum, so
    ``|thetahat - theta|^2/(2 gamma)`` gives one term per estimate). A term is kept when it is
    ``c * base^2`` with ``c`` of known positive sign at positive parameters (sympy decides it from
    the symbols' assumptions, or at the loop's defaults), or ``c * core`` with ``core`` shown ``>= 0``
    by :func:`dzsym.prove.nonnegative.provably_nonnegative` (an energy ``c (1 - cos x1)``, with the facts
    of :mod:`dzsym.model.smooth`); anything else makes this raise, since the level-set bounds need every
    term ``>= 0``.

    Raises
    ------
    ModelError
        If the loop has no ``V`` output or a term of it is not shown nonnegative.
    """
    hit = _TERMS.get(id(loop))
    if hit is not None and hit[0] is loop:  # loops are immutable: read once, not per run
        return hit[1]
    terms = _read_terms(loop)
    _TERMS[id(loop)] = (loop, terms)
    return terms


_TERMS: dict = {}


def _read_terms(loop) -> tuple:
    if "V" not in loop.outputs:
        raise ModelError(f"closed loop {loop.name!r} has no 'V' output to read the level sets from")
    states = set(loop.states)
    named = {}
    for name, expr in loop.outputs.items():
        if name != "V":
            named.setdefault(sp.sympify(expr), name)
    terms = []

    def positive(coefficient):
        return coefficient is not None and (coefficient.is_positive or (
            coefficient.free_symbols <= set(loop.parameters) and float(coefficient.xreplace(loop.defaults)) > 0))

    for term in _split_sum(loop.outputs["V"]):
        square = _square(term)
        coefficient, base = square if square else (None, None)
        if not positive(coefficient):
            # Not a square: a positive coefficient (free of states) times a core shown >= 0 with the facts.
            factors = sp.Mul.make_args(term)
            coefficient = sp.Mul(*[f for f in factors if not f.free_symbols & states])
            core = sp.Mul(*[f for f in factors if f.free_symbols & states])
            if not (positive(coefficient) and provably_nonnegative(core)):
                raise ModelError(f"closed loop {loop.name!r}: the term {term} of V is neither a positive multiple "
                                 "of a square nor c * (an expression shown >= 0, such as 1 - cos(x)), so the "
                                 "level sets V(t) <= V(0) do not bound it; write V as a sum of such terms")
            label = named.get(core) or ", ".join(sorted((str(s) for s in core.free_symbols & states),
                                                        key=[str(s) for s in loop.states].index))
            terms.append(LyapunovTerm(label, term, None, coefficient, core))
            continue
        label = named.get(base) or named.get(-base)
        if label is None:
            involved = sorted((str(s) for s in base.free_symbols & states), key=[str(s) for s in loop.states].index)
            label = ", ".join(involved) or str(base)
        terms.append(LyapunovTerm(label, term, base, coefficient))
    return tuple(terms)


