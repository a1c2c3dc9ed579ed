"""The actuator dead zone and its decomposition into a linear part and a bounded disturbance.

Notation (THEORY.md, both papers): command ``v`` (what the controller computes), actuator
output ``u = D(v)``; paper 001 calls them u(t) and w(t).

Notes
-----
Paper 001 eq. (2)::

    D(v) = m_r (v - b_r)   v >= b_r
         = 0               b_l < v < b_r
         = m_l (v - b_l)   v <= b_l,        b_r > 0, b_l < 0, m_r, m_l > 0

With equal slopes ``m_r = m_l = m`` (assumption A2) eqs. (3)-(4) give ``u = m v + d(v)``
with ``d(v) = -m b_r, -m v, -m b_l`` on the three pieces, and eq. (6) the bound
``|d(v)| <= rho = m_max max(b_r_max, -b_l_min)``. The tight bound on ``|d/m|`` is
``max(b_r, -b_l)``, so the robust gain condition ``k* >= rho/m_min`` is conservative by
the factor ``m_max/m_min``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from dzsym.errors import ModelError
from dzsym.model._validate import numeric_value, require

__all__ = [
    "DeadZone",
    "DeadZoneBounds",
    "BranchBound",
    "DisturbanceBoundProof",
    "dead_zone",
    "dead_zone_disturbance",
    "dead_zone_numpy",
    "prove_disturbance_bound",
]


def dead_zone(v, b_r, b_l, m_r, m_l=None) -> sp.Piecewise:
    """The symbolic dead-zone output ``D(v)`` (paper 001 eq. 2)."""
    m_l = m_r if m_l is None else m_l
    return sp.Piecewise(
        (m_r * (v - b_r), v >= b_r),
        (m_l * (v - b_l), v <= b_l),
        (0, True),
    )


def dead_zone_disturbance(v, b_r, b_l, m) -> sp.Piecewise:
    """The bounded part ``d(v)`` of ``D(v) = m v + d(v)`` for equal slopes (paper 001 eq. 4)."""
    return sp.Piecewise(
        (-m * b_r, v >= b_r),
        (-m * b_l, v <= b_l),
        (-m * v, True),
    )


def dead_zone_numpy(v, b_r, b_l, m_r, m_l=None):
    """``D(v)`` evaluated elementwise on arrays; agrees with :func:`dead_zone`."""
    m_l = m_r if m_l is None else m_l
    v = np.asarray(v, dtype=float)
    return np.where(v >= b_r, m_r * (v - b_r), np.where(v <= b_l, m_l * (v - b_l), 0.0))


@dataclass(frozen=True)
class DeadZone:
    """One dead zone ``D(v)`` with break points ``b_r > 0 > b_l`` and slopes ``m_r, m_l > 0``.

    Parameters may be numbers or sympy symbols; numbers are checked on construction.

    Examples
    --------
    >>> dz = DeadZone(b_r=0.5, b_l=-0.6, m_r=1.0)
    >>> float(dz.output(1.5))
    1.0
    """

    b_r: object
    b_l: object
    m_r: object
    m_l: object = None

    def __post_init__(self):
        if self.m_l is None:
            object.__setattr__(self, "m_l", self.m_r)
        require("b_r", self.b_r, lambda x: x > 0, "> 0 (right break point)")
        require("b_l", self.b_l, lambda x: x < 0, "< 0 (left break point)")
        require("m_r", self.m_r, lambda x: x > 0, "> 0 (right slope)")
        require("m_l", self.m_l, lambda x: x > 0, "> 0 (left slope)")

    @property
    def equal_slopes(self) -> bool:
        return sp.simplify(sp.sympify(self.m_r) - sp.sympify(self.m_l)) == 0

    @property
    def slope(self):
        """The common slope ``m``; only defined for equal slopes (assumption A2)."""
        if not self.equal_slopes:
            raise ModelError(
                f"m_r={self.m_r!r} and m_l={self.m_l!r} differ: the decomposition u = m v + d(v) "
                "of both papers needs equal slopes (assumption A2)"
            )
        return self.m_r

    def output(self, v):
        """``D(v)``: symbolic for a symbol, a sympy number for a number."""
        return dead_zone(sp.sympify(v), self.b_r, self.b_l, self.m_r, self.m_l)

    def disturbance(self, v):
        """``d(v)`` with ``D(v) = m v + d(v)`` (equal slopes only)."""
        return dead_zone_disturbance(sp.sympify(v), self.b_r, self.b_l, self.slope)

    def evaluate(self, v):
        """``D(v)`` on a numpy array (numeric parameters only)."""
        values = [numeric_value(p) for p in (self.b_r, self.b_l, self.m_r, self.m_l)]
        if any(p is None for p in values):
            raise ModelError("DeadZone.evaluate needs numeric parameters; substitute the symbols first")
        return dead_zone_numpy(v, *values)

    @property
    def tight_bound(self):
        """``max(b_r, -b_l)``: the least upper bound of ``|d(v)/m|`` over all ``v``."""
        return sp.Max(self.b_r, -self.b_l)


def _interval(field, pair, check_lo=None, requirement=""):
    try:
        lo, hi = pair
    except (TypeError, ValueError):
        raise ModelError(f"{field}={pair!r} must be a pair (min, max)") from None
    if check_lo is not None:
        require(f"{field}[min]", lo, check_lo, requirement)
        require(f"{field}[max]", hi, check_lo, requirement)
    lo_n, hi_n = numeric_value(lo), numeric_value(hi)
    if lo_n is not None and hi_n is not None and lo_n > hi_n:
        raise ModelError(f"{field}={pair!r} is inverted: min {lo!r} > max {hi!r}")
    return (lo, hi)


@dataclass(frozen=True)
class DeadZoneBounds:
    """Known bounds on the unknown dead-zone parameters (paper 001 assumption A4).

    Parameters
    ----------
    b_r, b_l, m : pair
        ``(min, max)`` of the right break point (> 0), the left break point (< 0) and the slope (> 0).
    """

    b_r: tuple
    b_l: tuple
    m: tuple

    def __post_init__(self):
        object.__setattr__(self, "b_r", _interval("b_r", self.b_r, lambda x: x > 0, "> 0"))
        object.__setattr__(self, "b_l", _interval("b_l", self.b_l, lambda x: x < 0, "< 0"))
        object.__setattr__(self, "m", _interval("m", self.m, lambda x: x > 0, "> 0"))

    @property
    def rho(self):
        """Paper 001 eq. (6): ``rho = max(m_max b_r_max, -m_max b_l_min)``."""
        return sp.Max(self.m[1] * self.b_r[1], -self.m[1] * self.b_l[0])

    @property
    def tight_bound(self):
        """``max(b_r_max, -b_l_min)``: the least upper bound of ``|d/m|`` over the bound box."""
        return sp.Max(self.b_r[1], -self.b_l[0])

    @property
    def paper_gain_bound(self):
        """``rho / m_min``: the papers' robust gain condition on ``k*``."""
        return self.rho / self.m[0]

    @property
    def conservatism(self):
        """How much larger the papers' ``rho/m_min`` is than the tight ``max(b_r_max, -b_l_min)``."""
        return sp.simplify(self.paper_gain_bound / self.tight_bound)

    def named_values(self, *, suffix: str = "") -> dict:
        """``{"m_min", "m_max", "rho"}``: the known bounds as numbers, by the symbol names claims use for them.

        ``suffix`` names one input channel's bounds of a multi-input plant (``"_2"``: ``rho_2``, ...).
        """
        return {f"m_min{suffix}": float(self.m[0]), f"m_max{suffix}": float(self.m[1]), f"rho{suffix}": float(self.rho)}

    def contains(self, dead_zone: DeadZone) -> bool:
        """Whether a numeric dead zone with equal slopes lies inside these bounds."""
        checks = [
            (self.b_r, dead_zone.b_r),
            (self.b_l, dead_zone.b_l),
            (self.m, dead_zone.slope),
        ]
        return all(bool(lo <= value <= hi) for (lo, hi), value in checks)


@dataclass(frozen=True)
class BranchBound:
    """One piece of ``d(v)``: where it applies, its expression and the largest ``|d|`` found on it."""

    condition: str
    expression: sp.Expr
    largest_abs: float
    rho: float

    @property
    def holds(self) -> bool:
        return self.largest_abs <= self.rho


@dataclass(frozen=True)
class DisturbanceBoundProof:
    """Result of :func:`prove_disturbance_bound`: ``|d(v)| <= rho`` piece by piece."""

    branches: tuple
    rho: float

    @property
    def holds(self) -> bool:
        return all(branch.holds for branch in self.branches)


def _is_multilinear(expr, variables) -> bool:
    return all(degree <= 1 for degree in sp.Poly(expr, *variables).degree_list())


def prove_disturbance_bound(bounds: DeadZoneBounds) -> DisturbanceBoundProof:
    """Show ``|d(v)| <= rho`` for every ``v`` and every dead zone inside ``bounds``, by case analysis.

    Notes
    -----
    No sampling: on each piece of ``d(v)`` the expression is affine in ``v`` and multilinear in
    ``(m, b_r, b_l)`` (checked, not assumed). An affine function's absolute value is largest at an
    end of the piece's ``v``-interval (an unbounded piece must not depend on ``v``), and a
    multilinear function on a box takes its extremes at the box's vertices. So the supremum of
    ``|d|`` on each piece is the largest of finitely many vertex values, computed exactly.
    """
    v, m, b_r, b_l = sp.symbols("v m b_r b_l", real=True)
    box = {m: bounds.m, b_r: bounds.b_r, b_l: bounds.b_l}
    if any(numeric_value(x) is None for pair in box.values() for x in pair):
        raise ModelError("prove_disturbance_bound needs numeric bounds")
    rho = float(bounds.rho)
    pieces = [
        ("v >= b_r", -m * b_r, [None]),
        ("b_l < v < b_r", -m * v, [b_l, b_r]),
        ("v <= b_l", -m * b_l, [None]),
    ]
    results = []
    for condition, expression, v_ends in pieces:
        if v_ends == [None]:
            if expression.has(v):
                raise ModelError(f"piece {condition}: d depends on v on an unbounded interval")
            candidates = [expression]
        else:
            candidates = [expression.subs(v, end) for end in v_ends]
        largest = 0.0
        for candidate in candidates:
            if not _is_multilinear(sp.expand(candidate), list(box)):
                raise ModelError(f"piece {condition}: {candidate} is not multilinear in the parameters")
            for vertex in itertools.product(*box.values()):
                value = abs(float(candidate.subs(dict(zip(box, vertex)))))
                largest = max(largest, value)
        results.append(BranchBound(condition, expression, largest, rho))
    return DisturbanceBoundProof(tuple(results), rho)
