"""Matrix conditions written in one line, encoded soundly as assumptions the provers decide.

``B^T P_z + P_z B <= -Q_z``, ``Q_z >= 0`` or ``P_z > 0`` for symbolic matrices become scalar
:class:`~dzsym.derive.derivation.Assumption` relations by Sylvester's criteria:

- a symmetric matrix is positive **semidefinite** iff *every* principal minor is ``>= 0`` (the
  leading ones alone do not suffice: ``diag(0, -1)`` has leading minors ``0, 0``);
- it is positive **definite** iff every *leading* principal minor is ``> 0``.

A diagonal matrix needs only its diagonal entries (every other principal minor is a product of
them), which keeps the relation linear in the entries where it can be.
"""

from __future__ import annotations

from itertools import combinations

import sympy as sp

from dzsym.derive.derivation import Assumption
from dzsym.errors import DerivationError

__all__ = ["positive_semidefinite", "positive_definite", "matrix_inequality"]


def _symmetric(name: str, matrix) -> sp.Matrix:
    matrix = sp.Matrix(matrix)
    if matrix.rows != matrix.cols:
        raise DerivationError(f"assumption {name!r}: the matrix is {matrix.rows}x{matrix.cols}, not square")
    if any(sp.simplify(matrix[i, j] - matrix[j, i]) != 0 for i in range(matrix.rows) for j in range(i)):
        raise DerivationError(f"assumption {name!r}: the matrix is not symmetric; a definiteness condition "
                              "is stated for a symmetric matrix (use (M + M^T)/2)")
    return matrix


def _is_diagonal(matrix: sp.Matrix) -> bool:
    return all(matrix[i, j] == 0 for i in range(matrix.rows) for j in range(matrix.cols) if i != j)


def positive_semidefinite(name: str, matrix, statement: str = "") -> Assumption:
    """``matrix >= 0``: every principal minor ``>= 0`` (the diagonal entries for a diagonal matrix).

    Examples
    --------
    >>> import sympy as sp
    >>> q1, q2 = sp.symbols("q1 q2", real=True)
    >>> positive_semidefinite("Q >= 0", sp.diag(q1, q2)).relation
    (q1 >= 0) & (q2 >= 0)
    """
    matrix = _symmetric(name, matrix)
    n = matrix.rows
    if _is_diagonal(matrix):
        minors = [matrix[j, j] >= 0 for j in range(n)]
    else:
        minors = [matrix.extract(list(c), list(c)).det() >= 0 for size in range(1, n + 1)
                  for c in combinations(range(n), size)]
    return Assumption(name, sp.And(*minors), statement or f"{name}: every principal minor >= 0")


def positive_definite(name: str, matrix, statement: str = "") -> Assumption:
    """``matrix > 0``: every leading principal minor ``> 0`` (the diagonal entries for a diagonal matrix)."""
    matrix = _symmetric(name, matrix)
    n = matrix.rows
    if _is_diagonal(matrix):
        minors = [matrix[j, j] > 0 for j in range(n)]
    else:
        minors = [matrix[:k, :k].det() > 0 for k in range(1, n + 1)]
    return Assumption(name, sp.And(*minors), statement or f"{name}: every leading principal minor > 0")


def matrix_inequality(name: str, lhs, rhs, statement: str = "") -> Assumption:
    """``lhs <= rhs`` in the semidefinite order: ``rhs - lhs >= 0`` (:func:`positive_semidefinite`).

    Examples
    --------
    Assumption A3 of paper 000, ``B^T P_z + P_z B <= -Q_z``, for a diagonal ``B``:

    >>> import sympy as sp
    >>> b, p, q = sp.symbols("b p q", real=True)
    >>> B, P, Q = sp.diag(b, b), sp.diag(p, p), sp.diag(q, q)
    >>> matrix_inequality("A3", B.T * P + P * B, -Q).relation
    -2*b*p - q >= 0
    """
    return positive_semidefinite(name, sp.Matrix(rhs) - sp.Matrix(lhs), statement)
