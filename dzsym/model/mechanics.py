"""Fully actuated Euler-Lagrange plants, ``M(q) q'' + C(q, q') q' + g(q) = tau``, and the facts their laws use.

A robot arm's adaptive laws (Slotine and Li's, and their dead-zone variants) rest on three facts of
the plant, each checked here for the user's own ``M``, ``C`` and ``g`` rather than assumed:

- ``M(q)`` is symmetric (so ``d/dt (s^T M s / 2) = s^T M s' + s^T M' s / 2``);
- ``M' - 2 C`` is skew-symmetric (Slotine and Li 1987; Spong, Hutchinson and Vidyasagar, *Robot
  Modeling and Control*, the properties of the dynamic equations): ``s^T (M' - 2 C) s = 0`` for every ``s``,
  which holds for the ``C`` built from the Christoffel symbols of ``M`` and not for every ``C``
  with the same ``C(q, q') q'``;
- the dynamics are linear in a parameter vector ``theta``: ``M(q) a + C(q, q') b + g(q) =
  Y(q, q', b, a) theta`` for all ``a``, ``b`` (the regressor ``Y``; ``b = q_r'``, ``a = q_r''``
  in Slotine and Li's law).

``M``, ``C`` and ``g`` are written in the base parameters ``theta`` (the entries of ``theta`` are
symbols); ``parameters`` gives each as an expression of physical constants (masses, lengths,
gravity, a payload), whose true values a simulation uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from dzsym.errors import ModelError

__all__ = ["EulerLagrangePlant", "PlantFact", "christoffel_coriolis"]


@dataclass(frozen=True)
class PlantFact:
    """One checked fact of a plant: its name, the statement, whether it holds, and what was computed.

    ``residual`` is the matrix (or expression) that must vanish identically for the fact to hold
    (``(M' - 2C) + (M' - 2C)^T`` for the skew-symmetry), after ``sympy.simplify``.
    """

    name: str
    statement: str
    holds: bool
    residual: object
    source: str = ""

    def __str__(self):
        verdict = "holds identically" if self.holds else f"FAILS: {self.residual} is not identically zero"
        return f"{self.name} ({self.statement}): {verdict}"


def _identically_zero(expr) -> bool:
    expr = sp.sympify(expr)
    return sp.expand(expr) == 0 or sp.simplify(expr) == 0


def christoffel_coriolis(mass: sp.Matrix, q, qdot) -> sp.Matrix:
    """The Coriolis matrix of ``mass`` from its Christoffel symbols of the first kind.

    ``C_kj = sum_i c_ijk qdot_i`` with ``c_ijk = (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) / 2``: the
    ``C`` for which ``M' - 2C`` is skew-symmetric.
    """
    n = len(q)
    return sp.Matrix(n, n, lambda k, j: sp.expand(sum(
        (sp.diff(mass[k, j], q[i]) + sp.diff(mass[k, i], q[j]) - sp.diff(mass[i, j], q[k])) / 2 * qdot[i]
        for i in range(n))))


@dataclass(frozen=True)
class EulerLagrangePlant:
    """``M(q) q'' + C(q, q') q' + g(q) = tau``, one actuator per joint.

    Parameters
    ----------
    name : str
    time : Symbol
    q, qdot : tuple of Symbol
        The joint positions and velocities (the plant's states, in this order).
    mass, coriolis : Matrix
        ``M(q)`` (n x n, symmetric) and ``C(q, q')``, in ``q``, ``qdot`` and ``theta``.
    gravity : Matrix
        ``g(q)`` (n x 1).
    theta : tuple of Symbol
        The base parameters the dynamics are linear in (unknown to the law).
    parameters : dict
        ``{theta_i: expression of physical constants}``.
    true_values : dict
        ``{physical constant: value}`` for simulation.
    """

    name: str
    time: sp.Symbol
    q: tuple
    qdot: tuple
    mass: sp.Matrix
    coriolis: sp.Matrix
    gravity: sp.Matrix
    theta: tuple
    parameters: dict = field(default_factory=dict)
    true_values: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.q)
        if len(self.qdot) != n or n == 0:
            raise ModelError(f"plant {self.name!r}: q and qdot must have one entry per joint ({n} and {len(self.qdot)})")
        for role, matrix, shape in (("mass", self.mass, (n, n)), ("coriolis", self.coriolis, (n, n)),
                                    ("gravity", self.gravity, (n, 1))):
            if not isinstance(matrix, sp.MatrixBase) or matrix.shape != shape:
                raise ModelError(f"plant {self.name!r}: {role}={matrix!r} must be a {shape[0]} x {shape[1]} sympy Matrix")
        missing = [str(p) for p in self.theta if p not in self.parameters]
        if self.parameters and missing:
            raise ModelError(f"plant {self.name!r}: parameters gives no expression for {missing}")

    @property
    def joints(self) -> int:
        return len(self.q)

    def mass_rate(self, qdot=None) -> sp.Matrix:
        """``M' = sum_k dM/dq_k q_k'`` (``qdot`` the velocities, the plant's own by default)."""
        qdot = self.qdot if qdot is None else qdot
        return sum((sp.diff(self.mass, qk) * vk for qk, vk in zip(self.q, qdot)), sp.zeros(self.joints))

    def symmetry(self) -> PlantFact:
        """``M = M^T``, checked entry by entry."""
        residual = (self.mass - self.mass.T).applyfunc(sp.simplify)
        return PlantFact("symmetric inertia", "M(q) = M(q)^T", residual == sp.zeros(self.joints), residual,
                         "the kinetic energy q'^T M q'/2")

    def skew_symmetry(self) -> PlantFact:
        """``N = M' - 2C`` skew-symmetric: ``N + N^T = 0`` identically, for this plant's ``M`` and ``C``."""
        N = self.mass_rate() - 2 * self.coriolis
        residual = (N + N.T).applyfunc(lambda e: sp.simplify(sp.expand(e)))
        holds = all(_identically_zero(e) for e in residual)
        return PlantFact("skew-symmetry of M' - 2C", "s^T (M' - 2C) s = 0 for every s", holds, residual,
                         "Slotine and Li (1987); Spong, Hutchinson and Vidyasagar, Robot Modeling and Control")

    def regressor(self, velocity, acceleration) -> sp.Matrix:
        """``Y`` with ``M(q) a + C(q, q') b + g(q) = Y theta`` (``b = velocity``, ``a = acceleration``).

        Raises
        ------
        ModelError
            When the dynamics are not linear in ``theta`` (``Y`` would depend on it).
        """
        b, a = sp.Matrix(velocity), sp.Matrix(acceleration)
        torque = (self.mass * a + self.coriolis * b + self.gravity).applyfunc(sp.expand)
        Y = torque.jacobian(sp.Matrix(self.theta)).applyfunc(sp.expand)
        stray = sorted({str(s) for s in Y.free_symbols & set(self.theta)})
        rest = (torque - Y * sp.Matrix(self.theta)).applyfunc(sp.expand)
        if stray or any(e != 0 for e in rest):
            raise ModelError(f"plant {self.name!r}: M a + C b + g is not linear in theta={self.theta} "
                             f"(the regressor depends on {stray or 'a part free of theta'}); a Slotine-Li law needs "
                             "M, C and g linear in the base parameters")
        return Y

    def facts(self) -> tuple:
        """The plant's checked facts: symmetric ``M`` and skew-symmetric ``M' - 2C``."""
        return (self.symmetry(), self.skew_symmetry())

    def theta_values(self) -> dict:
        """``{theta_i: value}`` at the true physical constants."""
        return {k: float(sp.sympify(v).xreplace(self.true_values)) for k, v in self.parameters.items()}
