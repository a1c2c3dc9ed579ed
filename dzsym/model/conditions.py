"""Design-condition checks a researcher wants before simulating.

Each check returns a :class:`ConditionResult`: ``holds``, ``violated`` (with the numbers that
violate it) or ``unknown`` (the check could not decide), never a bare bool.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mpmath
import numpy as np
import sympy as sp

from dzsym.errors import ModelError
from dzsym.model.deadzone import DeadZoneBounds
from dzsym.model.plants import PlantA, PlantB, input_vector, shift_matrix

__all__ = [
    "ConditionResult",
    "check_robust_gain",
    "check_hji",
    "check_linear_part",
    "check_observer_dissipation",
    "check_projection_bounds",
    "check_plant_linear_part",
    "check_projection_sets",
]

HOLDS, VIOLATED, UNKNOWN = "holds", "violated", "unknown"


@dataclass(frozen=True)
class ConditionResult:
    """The outcome of one design-condition check."""

    name: str
    status: str
    statement: str
    values: dict = field(default_factory=dict)
    detail: str = ""

    @property
    def holds(self) -> bool:
        return self.status == HOLDS

    def __str__(self):
        extra = f" ({self.detail})" if self.detail else ""
        return f"{self.name}: {self.status}: {self.statement}{extra}"


def _float(field_name, value):
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{field_name}={value!r} must be a number for this check") from None


def check_robust_gain(k_star, bounds: DeadZoneBounds) -> ConditionResult:
    """``k* >= rho/m_min`` (paper 001 after eq. 11; paper 000 theorem 1)."""
    k_star = _float("k_star", k_star)
    needed = float(bounds.paper_gain_bound)
    tight = float(bounds.tight_bound)
    values = {"k_star": k_star, "rho/m_min": needed, "max(b_r_max, -b_l_min)": tight}
    status = HOLDS if k_star >= needed else VIOLATED
    detail = f"the tight requirement is k* >= {tight:.4g}; rho/m_min is {needed / tight:.3g}x larger"
    return ConditionResult("robust gain", status, f"k* = {k_star:.4g} >= rho/m_min = {needed:.4g}", values, detail)


def check_hji(k_d, gamma_inf, delta, h) -> ConditionResult:
    """Paper 001 eq. (13): ``-k_d + (1/gamma_inf^2 - 1/delta)/4 + h <= 0``."""
    k_d, gamma_inf, delta, h = (_float(n, v) for n, v in
                                (("k_d", k_d), ("gamma_inf", gamma_inf), ("delta", delta), ("h", h)))
    for name, value in (("gamma_inf", gamma_inf), ("delta", delta)):
        if value <= 0:
            raise ModelError(f"{name}={value!r} must be > 0")
    lhs = -k_d + (1 / gamma_inf**2 - 1 / delta) / 4 + h
    status = HOLDS if lhs <= 0 else VIOLATED
    return ConditionResult(
        "HJI condition", status, f"-k_d + (1/gamma_inf^2 - 1/delta)/4 + h = {lhs:.4g} <= 0",
        {"k_d": k_d, "gamma_inf": gamma_inf, "delta": delta, "h": h, "lhs": lhs},
    )


def check_linear_part(M, h, *, poles=None, Q=None) -> ConditionResult:
    """``(M, h)`` controllable, and ``P > 0`` solving ``A^T P + P A = -Q`` for ``A = M - h K``.

    ``K`` places the closed-loop poles (python-control ``place``; default ``-1, -2, ..., -n``);
    ``Q`` defaults to the identity (paper 000 assumption A3 and remark 3).
    """
    import control  # imported here: python-control takes ~2 s to import

    M = np.asarray(sp.Matrix(M).evalf(), dtype=float)
    h = np.asarray(sp.Matrix(h).evalf(), dtype=float).reshape(-1, 1)
    n = M.shape[0]
    if M.shape != (n, n) or h.shape != (n, 1):
        raise ModelError(f"M has shape {M.shape} and h {h.shape}: expected (n, n) and (n, 1)")
    rank = int(np.linalg.matrix_rank(control.ctrb(M, h)))
    if rank < n:
        return ConditionResult("linear part", VIOLATED, f"rank ctrb(M, h) = {rank} < n = {n}", {"rank": rank})
    poles = [-(k + 1.0) for k in range(n)] if poles is None else list(poles)
    Q = np.eye(n) if Q is None else np.asarray(Q, dtype=float)
    K = np.atleast_2d(control.place(M, h, poles))
    A = M - h @ K
    P = control.lyap(A.T, Q)
    eigenvalues = np.linalg.eigvalsh((P + P.T) / 2)
    status = HOLDS if eigenvalues.min() > 0 else VIOLATED
    return ConditionResult(
        "linear part", status,
        f"(M, h) controllable (rank {rank}); P > 0 for A = M - hK (min eig {eigenvalues.min():.3g})",
        {"K": K.ravel().tolist(), "P": P.tolist(), "poles": poles},
    )


def _interval_upper(func, box):
    """A rigorous upper bound of ``func`` on ``box`` by mpmath interval arithmetic."""
    value = func(*[mpmath.iv.mpf([lo, hi]) for lo, hi in box])
    return float(mpmath.iv.mpf(value).b)


def _bisect_nonpositive(expr, variables, box, *, depth=12):
    """Prove ``expr <= 0`` on ``box`` by interval branch-and-bound, or find a point where it is > 0.

    Returns ``(status, point)``.
    """
    modules = [{"Abs": abs, "exp": mpmath.iv.exp, "sin": mpmath.iv.sin, "cos": mpmath.iv.cos}, mpmath.iv]
    interval = sp.lambdify(variables, expr, modules=modules)
    pointwise = sp.lambdify(variables, expr, modules="math")
    pending = [(tuple(box), 0)]
    undecided = False
    while pending:
        cell, level = pending.pop()
        centre = [(lo + hi) / 2 for lo, hi in cell]
        if pointwise(*centre) > 0:
            return VIOLATED, dict(zip(map(str, variables), centre))
        if _interval_upper(interval, cell) <= 0:
            continue
        if level >= depth:
            undecided = True
            continue
        widest = max(range(len(cell)), key=lambda k: cell[k][1] - cell[k][0])
        lo, hi = cell[widest]
        for half in ((lo, (lo + hi) / 2), ((lo + hi) / 2, hi)):
            pending.append((cell[:widest] + (half,) + cell[widest + 1:], level + 1))
    return (UNKNOWN if undecided else HOLDS), None


def check_observer_dissipation(B, P_z, Q_z, region: dict) -> ConditionResult:
    """``B`` diagonal and ``B^T P_z + P_z B <= -Q_z`` on ``region`` (paper 000 assumption A3).

    Parameters
    ----------
    B : matrix of Expr
        ``B(x)``, p x p.
    P_z, Q_z : sequence of float
        The diagonals of ``P_z > 0`` and ``Q_z >= 0``.
    region : dict
        ``{symbol: (lo, hi)}``, the box of states on which the inequality is claimed.

    Notes
    -----
    For diagonal matrices the inequality is ``2 p_j B_jj(x) + q_j <= 0`` entry by entry. Each is
    decided by sympy's sign reasoning, then by interval branch-and-bound on the box: a proof, a
    point that violates it, or ``unknown``.
    """
    B = sp.Matrix(B)
    p = B.shape[0]
    if B.shape != (p, p):
        raise ModelError(f"B has shape {B.shape}: expected square")
    P_z, Q_z = list(map(float, P_z)), list(map(float, Q_z))
    if len(P_z) != p or len(Q_z) != p:
        raise ModelError(f"P_z and Q_z need {p} diagonal entries, got {len(P_z)} and {len(Q_z)}")
    if min(P_z) <= 0 or min(Q_z) < 0:
        raise ModelError(f"P_z={P_z!r} must be > 0 and Q_z={Q_z!r} >= 0")
    off = [(i, j) for i in range(p) for j in range(p) if i != j and sp.simplify(B[i, j]) != 0]
    if off:
        return ConditionResult("observer dissipation", VIOLATED, "B(x) diagonal", {"off_diagonal": off},
                               "B^T D P_z + D P_z B need not be <= 0 for a non-diagonal B")
    variables = list(region)
    status = HOLDS
    witness = {}
    for j in range(p):
        entry = 2 * P_z[j] * B[j, j] + Q_z[j]
        if entry.is_nonpositive:
            continue
        result, point = _bisect_nonpositive(entry, variables, [region[v] for v in variables])
        if result == VIOLATED:
            return ConditionResult("observer dissipation", VIOLATED, f"2 p_{j} B_{j}{j} + q_{j} <= 0",
                                   {"row": j, "at": point})
        if result == UNKNOWN:
            status, witness = UNKNOWN, {"row": j}
    box = ", ".join(f"{v} in [{lo}, {hi}]" for v, (lo, hi) in region.items())
    return ConditionResult("observer dissipation", status, f"B diagonal, B^T P_z + P_z B <= -Q_z on {box}",
                           witness)


def check_projection_bounds(name, upper, true_range) -> ConditionResult:
    """A projection set's upper edge is at least the largest true value the bounds admit."""
    upper, largest = _float(f"{name} upper bound", upper), _float(f"{name} true value", true_range)
    status = HOLDS if upper >= largest else VIOLATED
    return ConditionResult(f"projection {name}", status, f"upper edge {upper:.4g} >= true {largest:.4g}",
                           {"upper": upper, "true": largest})


def check_plant_linear_part(example) -> ConditionResult:
    """:func:`check_linear_part` of an example's plant: the chain of integrators (class A) or ``(M, h)`` (class B)."""
    plant = example.plant
    if isinstance(plant, PlantA):
        gain = plant.gain.subs(example.true_values)
        return check_linear_part(shift_matrix(plant.order), input_vector(plant.order, gain))
    if isinstance(plant, PlantB):
        return check_linear_part(plant.M, plant.h)
    raise ModelError(f"plant of type {type(plant).__name__} is neither class A nor class B")


def check_projection_sets(example, *, phi: tuple, psi_upper: tuple, beta_upper=None) -> list:
    """Paper 000's projection sets against the true values the example's bounds admit.

    ``Phi = 1/m`` must lie in ``phi = (lower, upper)`` for every admissible slope, each
    ``|Psi_i| = |Theta_i|/m`` below ``psi_upper[i]``, and ``beta = max(b_r, -b_l)`` below ``beta_upper``.
    """
    plant, bounds = example.plant, example.bounds
    if len(psi_upper) != len(plant.parameters):
        raise ModelError(f"psi_upper has {len(psi_upper)} entries for {len(plant.parameters)} parameters")
    m_lo, m_hi = (float(m) for m in bounds.m)
    phi_lo, phi_hi = (_float("Phi bound", v) for v in phi)
    results = [check_projection_bounds("Phi", phi_hi, 1 / m_lo), ConditionResult(
        "projection Phi (lower)", HOLDS if phi_lo <= 1 / m_hi else VIOLATED,
        f"lower edge {phi_lo:.4g} <= smallest true {1 / m_hi:.4g}")]
    for i, (theta, upper) in enumerate(zip(plant.parameters, psi_upper)):
        largest = abs(float(theta.subs(example.true_values))) / m_lo
        results.append(check_projection_bounds(f"Psi_{i + 1}", upper, largest))
    if beta_upper is not None:
        results.append(check_projection_bounds("beta", beta_upper, float(bounds.tight_bound)))
    return results
