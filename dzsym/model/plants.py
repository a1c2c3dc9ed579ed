"""The two plant classes of THEORY.md as plain data holding sympy expressions.

Class A (paper 001 eq. 1)::

    x^(n) + sum_i a_i Y_i(x, t) = b u,   u = D(v),   b > 0, a_i unknown, Y_i known

Class B (paper 000 eq. 1, reconstructed)::

    x' = M x + h [ f0(x) + f(x)^T Theta + Z^T G(x) Theta + u ],   Z' = B(x) Z + a(x)

with ``M`` the shift matrix, ``h = [0, ..., 0, w]``, ``G`` with at most one nonzero per row and
``B`` diagonal (the dual-observer structure the proofs need).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from dzsym.errors import ModelError
from dzsym.model._validate import require

__all__ = ["PlantA", "PlantB", "shift_matrix", "input_vector"]


def _symbols(name, values, expected_len=None):
    values = tuple(values)
    for value in values:
        if not isinstance(value, sp.Symbol):
            raise ModelError(f"{name} must hold sympy Symbols, got {value!r}")
    if expected_len is not None and len(values) != expected_len:
        raise ModelError(f"{name} has {len(values)} entries, expected {expected_len}")
    return values


def _matrix(name, value, shape):
    try:
        matrix = sp.Matrix(value)
    except (TypeError, ValueError) as error:
        raise ModelError(f"{name}={value!r} is not a matrix: {error}") from None
    if matrix.shape != shape:
        raise ModelError(f"{name} has shape {matrix.shape}, expected {shape}")
    return sp.ImmutableMatrix(matrix)


def shift_matrix(n: int) -> sp.ImmutableMatrix:
    """``M = [[0, I_(n-1)], [0, 0]]``, the chain of integrators."""
    return sp.ImmutableMatrix(n, n, lambda i, j: 1 if j == i + 1 else 0)


def input_vector(n: int, w) -> sp.ImmutableMatrix:
    """``h = [0, ..., 0, w]^T``."""
    return sp.ImmutableMatrix(n, 1, lambda i, j: w if i == n - 1 else 0)


@dataclass(frozen=True)
class PlantA:
    """Class A: ``x^(n) = -sum_i a_i Y_i(x, t) + b u`` (paper 001 eq. 1).

    Parameters
    ----------
    states : tuple of Symbol
        ``(x, x', ..., x^(n-1))``.
    coefficients : tuple of Symbol
        The unknown ``a_i``.
    regressors : tuple of Expr
        The known ``Y_i(x, t)``, one per coefficient.
    gain : Symbol
        The unknown high-frequency gain ``b > 0``.
    time : Symbol
        ``t``.
    """

    name: str
    states: tuple
    coefficients: tuple
    regressors: tuple
    gain: sp.Symbol
    time: sp.Symbol
    actuator: sp.Symbol = field(default_factory=lambda: sp.Symbol("u", real=True))

    def __post_init__(self):
        object.__setattr__(self, "states", _symbols("states", self.states))
        if not self.states:
            raise ModelError("states=() must hold n >= 1 symbols")
        object.__setattr__(self, "coefficients", _symbols("coefficients", self.coefficients))
        regressors = tuple(sp.sympify(y) for y in self.regressors)
        if len(regressors) != len(self.coefficients):
            raise ModelError(
                f"regressors has {len(regressors)} entries but coefficients has {len(self.coefficients)}"
            )
        object.__setattr__(self, "regressors", regressors)
        require("gain", self.gain, lambda x: x > 0, "> 0 (class A needs b > 0)")

    @property
    def order(self) -> int:
        return len(self.states)

    def highest_derivative(self, u=None) -> sp.Expr:
        """``x^(n)`` as a function of the states, time and the actuator output ``u``."""
        u = self.actuator if u is None else u
        return -sum(a * y for a, y in zip(self.coefficients, self.regressors)) + self.gain * u

    def rates(self, u=None) -> sp.ImmutableMatrix:
        """The state derivative ``[x', ..., x^(n)]``."""
        return sp.ImmutableMatrix(list(self.states[1:]) + [self.highest_derivative(u)])


@dataclass(frozen=True)
class PlantB:
    """Class B: measured ``x`` in R^n, unmeasured ``Z`` in R^p, unknown ``Theta`` in R^q.

    Parameters
    ----------
    states, unmeasured, parameters : tuple of Symbol
        ``x``, ``Z`` and ``Theta``.
    parameter_signs : tuple of int
        The known sign (+1 or -1) of each ``Theta_i`` (paper 000 assumption A4).
    input_gain : Expr
        ``w > 0``, the last entry of ``h``.
    f0, f, G, B, a : Expr, sequence, matrix, matrix, sequence
        The known functions; ``G`` is p x q with at most one nonzero per row and ``B`` p x p diagonal.
    """

    name: str
    states: tuple
    unmeasured: tuple
    parameters: tuple
    parameter_signs: tuple
    input_gain: object
    f0: sp.Expr
    f: tuple
    G: sp.ImmutableMatrix
    B: sp.ImmutableMatrix
    a: tuple
    time: sp.Symbol
    actuator: sp.Symbol = field(default_factory=lambda: sp.Symbol("u", real=True))

    def __post_init__(self):
        states = _symbols("states", self.states)
        if not states:
            raise ModelError("states=() must hold n >= 1 symbols")
        object.__setattr__(self, "states", states)
        unmeasured = _symbols("unmeasured", self.unmeasured)
        parameters = _symbols("parameters", self.parameters)
        object.__setattr__(self, "unmeasured", unmeasured)
        object.__setattr__(self, "parameters", parameters)
        p, q = len(unmeasured), len(parameters)
        signs = tuple(self.parameter_signs)
        if len(signs) != q or any(sign not in (1, -1) for sign in signs):
            raise ModelError(f"parameter_signs={signs!r} must hold {q} entries, each +1 or -1")
        object.__setattr__(self, "parameter_signs", signs)
        require("input_gain", self.input_gain, lambda x: x > 0, "> 0 (w in h = [0, ..., w])")
        object.__setattr__(self, "f0", sp.sympify(self.f0))
        f = tuple(sp.sympify(e) for e in self.f)
        if len(f) != q:
            raise ModelError(f"f has {len(f)} entries, expected q={q} (one per parameter)")
        object.__setattr__(self, "f", f)
        G = _matrix("G", self.G, (p, q))
        for row in range(p):
            nonzero = [col for col in range(q) if G[row, col] != 0]
            if len(nonzero) > 1:
                raise ModelError(
                    f"G row {row} has nonzeros in columns {nonzero}: class B needs at most one per row "
                    "(each unmeasured state couples with one parameter)"
                )
        object.__setattr__(self, "G", G)
        B = _matrix("B", self.B, (p, p))
        off_diagonal = [(i, j) for i in range(p) for j in range(p) if i != j and B[i, j] != 0]
        if off_diagonal:
            raise ModelError(f"B has off-diagonal nonzeros at {off_diagonal}: class B needs B diagonal")
        object.__setattr__(self, "B", B)
        a = tuple(sp.sympify(e) for e in self.a)
        if len(a) != p:
            raise ModelError(f"a has {len(a)} entries, expected p={p}")
        object.__setattr__(self, "a", a)

    @property
    def order(self) -> int:
        return len(self.states)

    @property
    def M(self) -> sp.ImmutableMatrix:
        return shift_matrix(self.order)

    @property
    def h(self) -> sp.ImmutableMatrix:
        return input_vector(self.order, self.input_gain)

    def coupling_columns(self) -> tuple:
        """For each row j of ``G`` the column k(j) of its nonzero (``None`` for a zero row)."""
        return tuple(
            next((k for k in range(len(self.parameters)) if self.G[j, k] != 0), None)
            for j in range(len(self.unmeasured))
        )

    def bracket(self, u=None) -> sp.Expr:
        """``f0 + f^T Theta + Z^T G Theta + u``: the scalar that ``w`` multiplies."""
        u = self.actuator if u is None else u
        theta = sp.Matrix(self.parameters)
        z = sp.Matrix(self.unmeasured)
        coupling = (z.T * self.G * theta)[0, 0] if self.unmeasured else 0
        return self.f0 + (sp.Matrix(self.f).T * theta)[0, 0] + coupling + u

    def rates(self, u=None) -> tuple:
        """``(x', Z')`` as sympy matrices."""
        x = sp.Matrix(self.states)
        x_rate = self.M * x + self.h * self.bracket(u)
        z_rate = self.B * sp.Matrix(self.unmeasured) + sp.Matrix(self.a)
        return sp.ImmutableMatrix(x_rate), sp.ImmutableMatrix(z_rate)
