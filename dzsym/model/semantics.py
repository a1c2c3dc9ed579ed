"""The numeric semantics of the nonsmooth functions and of sign assumptions, in one table.

Every translator reads its meaning of ``sat``, ``sign``, ``Heaviside`` and ``Abs`` from here: the
region split (:mod:`dzsym.prove.regions`), the z3 and cvc5 printers, the numeric falsifier and the
CasADi translator (:mod:`dzsym.codegen.to_casadi`, which takes the constants only, so that the
generated C stays as it is).

Notes
-----
* ``sign(0) = 0`` (:data:`SIGN_AT_ZERO`), as in sympy and C.
* ``Heaviside(x) = 1/2`` at ``x = 0`` (:data:`HEAVISIDE_AT_ZERO`, sympy's default ``H0``);
  ``Heaviside(x, H0)`` takes the given ``H0`` there.
* ``sat(c) = c`` on ``-1 < c < 1`` and ``+-1`` outside (:data:`SAT_LIMIT`), closed at ``+-1``.
* :func:`pieces` gives each function as disjoint pieces ``(value, condition)`` that cover the real
  line; the SMT printers build nested ``If`` terms from them, the last piece being the default.
* Sign assumptions: :data:`SIGN_ASSUMPTIONS` are those every prover honours (in sampling, in the
  solvers and in exact confirmation); :func:`unsupported_assumptions` names any other.
"""

from __future__ import annotations

import sympy as sp

from dzsym.model.filtered_error import sat

__all__ = [
    "SIGN_AT_ZERO",
    "HEAVISIDE_AT_ZERO",
    "SAT_LIMIT",
    "SPLITTABLE",
    "SIGN_ASSUMPTIONS",
    "heaviside_at_zero",
    "pieces",
    "ite_from_pieces",
    "numeric_functions",
    "sign_assumptions",
    "unsupported_assumptions",
    "holds_for",
]

#: ``sign(0)``.
SIGN_AT_ZERO = sp.S.Zero
#: ``Heaviside(0)`` when no second argument is given (sympy's default).
HEAVISIDE_AT_ZERO = sp.S.Half
#: ``sat`` saturates at ``+-SAT_LIMIT``.
SAT_LIMIT = sp.S.One

#: The functions the region split takes apart (``Abs``, ``Min``, ``Max`` stay, as ``If`` terms).
SPLITTABLE = (sat, sp.sign, sp.Heaviside, sp.Piecewise)

#: The sign assumptions every prover honours, strongest first within a family.
SIGN_ASSUMPTIONS = ("zero", "positive", "negative", "nonnegative", "nonpositive", "nonzero", "integer")

# Assumption keys sympy derives from the supported ones (and harmless ones a real symbol carries).
_DERIVED = {"commutative", "complex", "real", "extended_real", "hermitian", "finite", "extended_positive",
            "extended_negative", "extended_nonnegative", "extended_nonpositive", "extended_nonzero"}
_FROM_INTEGER = {"rational", "algebraic"}
_FROM_ZERO = {"even", "rational", "algebraic", "integer"}


def heaviside_at_zero(expr):
    """The value ``H0`` of a ``Heaviside`` node at zero."""
    return expr.args[1] if len(expr.args) > 1 else HEAVISIDE_AT_ZERO


def pieces(atom) -> list:
    """``[(value, condition), ...]``: disjoint pieces covering every point, the last one the default.

    Raises
    ------
    TypeError
        For a node that is not ``sat``, ``sign``, ``Heaviside``, ``Abs`` or ``Piecewise``.
    """
    if isinstance(atom, sat):
        (c,) = atom.args
        return [(SAT_LIMIT, c >= SAT_LIMIT), (-SAT_LIMIT, c <= -SAT_LIMIT), (c, sp.And(c > -SAT_LIMIT, c < SAT_LIMIT))]
    if isinstance(atom, sp.sign):
        (c,) = atom.args
        return [(sp.S.One, c > 0), (sp.S.NegativeOne, c < 0), (SIGN_AT_ZERO, sp.Eq(c, 0))]
    if isinstance(atom, sp.Heaviside):
        c = atom.args[0]
        return [(sp.S.One, c > 0), (sp.S.Zero, c < 0), (heaviside_at_zero(atom), sp.Eq(c, 0))]
    if isinstance(atom, sp.Abs):
        (c,) = atom.args
        return [(c, c >= 0), (-c, c < 0)]
    if isinstance(atom, sp.Piecewise):
        result, earlier = [], []
        for piece in atom.args:
            condition = sp.And(piece.cond, *[sp.Not(e) for e in earlier])
            result.append((piece.expr, condition))
            earlier.append(piece.cond)
        return result
    raise TypeError(f"no piecewise semantics for {type(atom).__name__} ({atom})")


def ite_from_pieces(atom, translate, ite):
    """``If(c1, v1, If(c2, v2, ... vn))`` from :func:`pieces`, with ``translate`` for each part."""
    table = pieces(atom)
    result = translate(table[-1][0])
    for value, condition in reversed(table[:-1]):
        result = ite(translate(condition), translate(value), result)
    return result


def numeric_functions() -> dict:
    """Float implementations for ``sympy.lambdify`` (the falsifier): same values as :func:`pieces`."""
    limit, at_zero, h0 = float(SAT_LIMIT), float(SIGN_AT_ZERO), float(HEAVISIDE_AT_ZERO)
    return {
        "sat": lambda c: min(limit, max(-limit, c)),
        "sign": lambda c: 1.0 if c > 0 else (-1.0 if c < 0 else at_zero),
        "Abs": abs,
        "Heaviside": lambda c, h=h0: 1.0 if c > 0 else (0.0 if c < 0 else h),
    }


def sign_assumptions(symbol) -> tuple:
    """The supported sign assumptions ``symbol`` carries, without the implied ones (``positive``, not
    ``nonnegative`` as well)."""
    facts = []
    if symbol.is_zero:
        return ("zero",)
    if symbol.is_positive:
        facts.append("positive")
    elif symbol.is_negative:
        facts.append("negative")
    else:
        if symbol.is_nonnegative:
            facts.append("nonnegative")
        if symbol.is_nonpositive:
            facts.append("nonpositive")
        if symbol.is_nonzero:
            facts.append("nonzero")
    if symbol.is_integer:
        facts.append("integer")
    return tuple(facts)


def unsupported_assumptions(symbol) -> list:
    """The assumptions on ``symbol`` (true ones) that no prover honours (``prime``, ``even``, ...)."""
    allowed = set(SIGN_ASSUMPTIONS) | _DERIVED
    if symbol.is_integer:
        allowed |= _FROM_INTEGER
    if symbol.is_zero:
        allowed |= _FROM_ZERO
    return sorted(key for key, value in symbol.assumptions0.items() if value and key not in allowed)


def holds_for(assumption: str, value) -> bool:
    """Whether the exact number ``value`` satisfies the sign assumption named ``assumption``."""
    value = sp.sympify(value)
    return bool({
        "zero": lambda v: v == 0,
        "positive": lambda v: v > 0,
        "negative": lambda v: v < 0,
        "nonnegative": lambda v: v >= 0,
        "nonpositive": lambda v: v <= 0,
        "nonzero": lambda v: v != 0,
        "integer": lambda v: v.is_integer is True,
    }[assumption](value))
