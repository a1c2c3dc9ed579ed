"""The filtered tracking error, the boundary-layer tuning error and the convergence set.

Notes
-----
Both papers (001 eq. 7, 000 eq. 6): ``s = (d/dt + lambda)^(n-1) x_tilde_1 = Lambda^T x_tilde`` with
the binomial ``Lambda_k = C(n-1, k) lambda^(n-1-k)``, k = 0..n-1, and
``s' = Lambda_v^T x_tilde + x_tilde^(n)`` with ``Lambda_v = [0, Lambda_0, ..., Lambda_(n-2)]``.
The tuning error is ``s_eps = s - eps sat(s/eps)`` (000 eq. 8), zero inside ``|s| <= eps``, and
``d/dt (s_eps^2/2) = s_eps s'`` everywhere. If ``|s| <= eps`` from some time on, ``x_tilde``
converges to ``Omega_eps = { |x_tilde^(i)| <= 2^i lambda^(i-n+1) eps }``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from dzsym.errors import ModelError
from dzsym.model._validate import require

__all__ = [
    "sat",
    "tuning_error",
    "lambda_vector",
    "lambda_v_vector",
    "printed_lambda_vector",
    "LambdaDiscrepancy",
    "compare_printed_lambda",
    "filtered_error",
    "omega_eps_bounds",
    "in_omega_eps",
]


class sat(sp.Function):  # noqa: N801 - the papers' name
    """The saturation ``sat(c) = min(1, max(-1, c))`` (paper 001 eq. 11, 000 eq. 9).

    A named function rather than ``Min``/``Max`` so that derivations print as the papers write
    them and the provers can split on its three pieces.
    """

    nargs = 1
    is_real = True

    @classmethod
    def eval(cls, c):
        """``sat`` of a real number is the clip to ``[-1, 1]``; of an argument known to be >= 1 or <= -1, its sign."""
        if c.is_number and c.is_real:
            return sp.Max(-1, sp.Min(1, c))
        if c.is_extended_real:
            if (c - 1).is_nonnegative:
                return sp.S.One
            if (c + 1).is_nonpositive:
                return sp.S.NegativeOne
        return None

    def fdiff(self, argindex=1):
        (c,) = self.args
        return sp.Piecewise((1, sp.Abs(c) < 1), (0, True))

    def _eval_rewrite_as_Piecewise(self, c, **kwargs):
        return sp.Piecewise((1, c >= 1), (-1, c <= -1), (c, True))

    def _eval_rewrite_as_Max(self, c, **kwargs):
        return sp.Max(-1, sp.Min(1, c))

    def _latex(self, printer, exp=None):
        body = r"\operatorname{sat}\left(%s\right)" % printer._print(self.args[0])
        return body if exp is None else r"%s^{%s}" % (body, exp)


def _check_order(n):
    if isinstance(n, bool) or not isinstance(n, int | np.integer):
        raise ModelError(f"system order n={n!r} must be an integer >= 1")
    if n < 1:
        raise ModelError(f"system order n={n!r} must be >= 1")
    return int(n)


def tuning_error(s, eps):
    """``s_eps = s - eps sat(s/eps)``; needs ``eps > 0``."""
    require("eps", eps, lambda x: x > 0, "> 0 (boundary-layer width)")
    return s - eps * sat(s / eps)


def lambda_vector(n, lam) -> list:
    """``Lambda`` with ``s = Lambda^T x_tilde``: the coefficients of ``(d/dt + lambda)^(n-1)``."""
    n = _check_order(n)
    require("lambda", lam, lambda x: x > 0, "> 0 (filter pole)")
    return [sp.binomial(n - 1, k) * lam ** (n - 1 - k) for k in range(n)]


def lambda_v_vector(n, lam) -> list:
    """``Lambda_v = [0, Lambda_0, ..., Lambda_(n-2)]`` with ``s' = Lambda_v^T x_tilde + x_tilde^(n)``."""
    return [sp.S.Zero] + lambda_vector(n, lam)[:-1]


def printed_lambda_vector(n, lam) -> list:
    """``Lambda`` as both papers print it: ``[lambda^(n-1), (n-1) lambda^(n-2), ..., 1]``.

    Notes
    -----
    The ellipsis is read with the pattern the papers' ``Lambda_v`` makes explicit (its last entry
    is ``(n-1) lambda``): every middle entry is ``(n-1) lambda^(n-1-k)``, k = 1..n-2.
    """
    n = _check_order(n)
    require("lambda", lam, lambda x: x > 0, "> 0 (filter pole)")
    if n == 1:
        return [sp.S.One]
    return [lam ** (n - 1)] + [(n - 1) * lam ** (n - 1 - k) for k in range(1, n - 1)] + [sp.S.One]


@dataclass(frozen=True)
class LambdaDiscrepancy:
    """Where the printed ``Lambda`` differs from the binomial one for one order ``n``."""

    n: int
    binomial: tuple
    printed: tuple
    differing_entries: tuple

    @property
    def agrees(self) -> bool:
        return not self.differing_entries


def compare_printed_lambda(n, lam=None) -> LambdaDiscrepancy:
    """Compare :func:`printed_lambda_vector` with the exact expansion of ``(d/dt + lambda)^(n-1)``.

    The exact side is computed from the polynomial ``(p + lambda)^(n-1)`` itself, not from the
    binomial formula of :func:`lambda_vector`, so the comparison checks both.
    """
    n = _check_order(n)
    lam = sp.Symbol("lambda", positive=True) if lam is None else lam
    p = sp.Symbol("p")
    expansion = sp.Poly(sp.expand((p + lam) ** (n - 1)), p)
    exact = tuple(sp.expand(expansion.coeff_monomial(p**k)) for k in range(n))
    printed = tuple(sp.expand(c) for c in printed_lambda_vector(n, lam))
    differing = tuple(k for k in range(n) if sp.simplify(exact[k] - printed[k]) != 0)
    return LambdaDiscrepancy(n, exact, printed, differing)


def filtered_error(x_tilde, lam):
    """``s = Lambda^T x_tilde`` for the error vector ``[x_tilde, x_tilde', ..., x_tilde^(n-1)]``."""
    x_tilde = list(x_tilde)
    return sum(c * e for c, e in zip(lambda_vector(len(x_tilde), lam), x_tilde, strict=True))


def omega_eps_bounds(n, lam, eps) -> list:
    """Half-widths ``2^i lambda^(i-n+1) eps`` of ``Omega_eps``, i = 0..n-1."""
    n = _check_order(n)
    require("lambda", lam, lambda x: x > 0, "> 0 (filter pole)")
    require("eps", eps, lambda x: x > 0, "> 0 (boundary-layer width)")
    return [2**i * lam ** (i - n + 1) * eps for i in range(n)]


def in_omega_eps(x_tilde, lam, eps, *, tolerance=0.0) -> bool:
    """Whether the numeric error vector lies in ``Omega_eps`` enlarged by ``(1 + tolerance)``."""
    x_tilde = np.asarray(x_tilde, dtype=float)
    bounds = np.array([float(b) for b in omega_eps_bounds(len(x_tilde), lam, eps)])
    return bool(np.all(np.abs(x_tilde) <= bounds * (1.0 + tolerance)))
