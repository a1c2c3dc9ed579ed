"""Checks of the papers' boundedness claims on a simulated :class:`~dzsym.simulate.integrate.Trajectory`.

Each check returns a :class:`PropertyResult` (it never raises on a violation), so a property test
can assert ``result.holds`` and a sweep can report the worst margin. The tolerances are stated in
each result: they are the numerical side of a proved claim, not slack to make a test pass.

Notes
-----
- **bounded**: every state and output stays below a bound (claims W, S, T1, T2: all signals bounded).
- **in_sets**: every projected estimate stays in its set (paper 000 eqs. 12-13; exact, tolerance 0).
- **lyapunov**: ``V(t)`` nonincreasing up to ``atol + rtol max(V(0), 1)`` (W1: ``V' <= -k_d s_eps^2``;
  T1, T2: ``V' <= -k_d s_eps^2 - Z_tilde^T D Q_z Z_tilde/2``). The measured rise is
  ``max_i (V_i - min_{j <= i} V_j)``.
- **dissipation**: Sato's S2, ``int_0^t (h s^2 + delta v_h^2) <= gamma_inf^2 int_0^t (d/m)^2 + V(0) - V(t)``,
  integrals by the trapezoid rule on the samples; the margin is the largest excess of the left side.
- **omega_eps**: after ``t_after``, ``|x_tilde^(i)| <= (1 + tolerance) 2^i lambda^(i-n+1) eps``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dzsym.errors import ModelError
from dzsym.model.filtered_error import omega_eps_bounds

__all__ = [
    "PropertyResult",
    "check_bounded",
    "check_in_sets",
    "check_lyapunov_nonincreasing",
    "check_dissipation",
    "check_omega_eps",
    "check_omega_eps_approach",
    "check_claims",
    "check_case",
    "check_run",
    "OMEGA_MIN_T_FINAL",
    "DEFAULT_TOLERANCES",
]

#: The stated tolerances (see the module notes); override per call.
DEFAULT_TOLERANCES = {
    "bound": 1e4,
    "lyapunov_rtol": 1e-6,
    "lyapunov_atol": 1e-8,
    "dissipation_rtol": 1e-4,
    "dissipation_atol": 1e-8,
    "omega_eps_tolerance": 0.5,
    "omega_eps_shrink": 0.05,
}


@dataclass(frozen=True)
class PropertyResult:
    """The outcome of one property check.

    Parameters
    ----------
    name : str
        ``bounded``, ``in_sets``, ``lyapunov``, ``dissipation`` or ``omega_eps``.
    holds : bool
    measured : float
        The worst value measured (largest signal, largest excursion, largest rise, largest excess).
    allowed : float
        What ``measured`` is compared with (``holds`` iff ``measured <= allowed``).
    time : float
        The time of the worst sample (NaN when not meaningful).
    signal : str
        The signal where the worst value was found.
    detail : str
    """

    name: str
    holds: bool
    measured: float
    allowed: float
    time: float = float("nan")
    signal: str = ""
    detail: str = ""

    def __str__(self):
        verdict = "holds" if self.holds else "VIOLATED"
        where = f" ({self.signal} at t = {self.time:.4g} s)" if self.signal else ""
        return f"{self.name}: {verdict}, measured {self.measured:.4g} vs allowed {self.allowed:.4g}{where}. {self.detail}"


def _result(name, measured, allowed, time, signal, detail):
    return PropertyResult(name, bool(measured <= allowed), float(measured), float(allowed), float(time), signal, detail)


def check_bounded(run, *, bound: float | dict = DEFAULT_TOLERANCES["bound"]) -> PropertyResult:
    """Every state and output stays finite with ``|signal| <= bound`` (a number or ``{name: bound}``).

    The worst signal is the one with the largest ratio ``max|signal| / bound``.
    """
    worst = (-np.inf, "", np.nan, 0.0, 1.0)
    for name in run.names:
        values = np.asarray(run[name])
        limit = bound.get(name, DEFAULT_TOLERANCES["bound"]) if isinstance(bound, dict) else float(bound)
        magnitude = np.where(np.isfinite(values), np.abs(values), np.inf)
        i = int(np.argmax(magnitude))
        ratio = magnitude[i] / limit
        if ratio > worst[0]:
            worst = (ratio, name, run.t[i], magnitude[i], limit)
    ratio, name, time, magnitude, limit = worst
    return _result("bounded", magnitude / limit, 1.0, time, name,
                   f"max |{name}| = {magnitude:.4g} against the bound {limit:.4g} (measured as a fraction of it)")


def check_in_sets(run) -> PropertyResult:
    """Every projected estimate stays inside its set (no tolerance: projection is exact).

    The sets are those the run recorded in ``run.metadata["projection"]``.
    """
    sets = dict(run.metadata.get("projection", {}))
    if not sets:
        return PropertyResult("in_sets", True, 0.0, 0.0, detail="the law has no projected estimates")
    worst = (-np.inf, "", np.nan)
    for name, (lower, upper) in sets.items():
        values = np.asarray(run[name])
        excursion = np.maximum(lower - values, values - upper)
        excursion = np.where(np.isfinite(excursion), excursion, np.inf)
        i = int(np.argmax(excursion))
        if excursion[i] > worst[0]:
            worst = (excursion[i], name, run.t[i])
    excursion, name, time = worst
    return _result("in_sets", excursion, 0.0, time, name,
                   f"largest step outside [lower, upper] is {excursion:.3g} "
                   f"(negative: the closest approach to an edge); sets {sets}")


def check_lyapunov_nonincreasing(run, *, rtol: float = DEFAULT_TOLERANCES["lyapunov_rtol"],
                                 atol: float = DEFAULT_TOLERANCES["lyapunov_atol"], t_start: float = 0.0
                                 ) -> PropertyResult:
    """``V(t)`` is nonincreasing up to ``atol + rtol max(V(t_start), 1)``.

    The measured rise is ``max_i (V_i - min_{j <= i} V_j)`` over the samples with ``t >= t_start``.
    """
    part = run.window(t_start) if t_start > run.t[0] else run
    V = np.asarray(part["V"], dtype=float)
    if not np.all(np.isfinite(V)):
        i = int(np.argmax(~np.isfinite(V)))
        return PropertyResult("lyapunov", False, np.inf, 0.0, part.t[i], "V", "V is not finite")
    rise = V - np.minimum.accumulate(V)
    i = int(np.argmax(rise))
    allowed = atol + rtol * max(abs(V[0]), 1.0)
    return _result("lyapunov", rise[i], allowed, part.t[i], "V",
                   f"largest rise of V above an earlier value: {rise[i]:.3g} (V(0) = {V[0]:.6g}; "
                   f"tolerance atol={atol:g} + rtol={rtol:g} * max(V(0), 1))")


def _cumulative_trapezoid(t, y):
    out = np.zeros_like(y, dtype=float)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))
    return out


def check_dissipation(run, *, gamma_inf: float, h: float, delta: float | None = None,
                      rtol: float = DEFAULT_TOLERANCES["dissipation_rtol"],
                      atol: float = DEFAULT_TOLERANCES["dissipation_atol"]) -> PropertyResult:
    """Sato's integrated dissipation inequality S2 along the run.

    ``int_0^t (h s^2 + delta v_h^2) <= gamma_inf^2 int_0^t (d/m)^2 + V(0) - V(t)`` for every sample
    time, up to ``atol + rtol (V(0) + gamma_inf^2 int_0^T (d/m)^2)``. ``delta`` defaults to the
    run's parameter ``delta``.
    """
    for label, value in (("gamma_inf", gamma_inf), ("h", h)):
        if not value > 0:
            raise ModelError(f"{label}={value!r} must be > 0")
    delta = float(run.parameters["delta"]) if delta is None else float(delta)
    t = run.t
    s, v_h, d = (np.asarray(run[k], dtype=float) for k in ("s", "v_h", "d_over_m"))
    V = np.asarray(run["V"], dtype=float)
    lhs = _cumulative_trapezoid(t, h * s**2 + delta * v_h**2)
    supply = gamma_inf**2 * _cumulative_trapezoid(t, d**2)
    excess = lhs - (supply + V[0] - V)
    excess = np.where(np.isfinite(excess), excess, np.inf)
    i = int(np.argmax(excess))
    scale = abs(V[0]) + abs(supply[-1])
    allowed = atol + rtol * scale
    return _result("dissipation", excess[i], allowed, t[i], "s",
                   f"largest excess of int(h s^2 + delta v_h^2) over gamma_inf^2 int (d/m)^2 + V(0) - V(t): "
                   f"{excess[i]:.3g} (gamma_inf={gamma_inf:g}, h={h:g}, delta={delta:g}; tolerance "
                   f"atol={atol:g} + rtol={rtol:g} * {scale:.4g})")


def check_omega_eps(run, *, t_after: float, tolerance: float = DEFAULT_TOLERANCES["omega_eps_tolerance"],
                    lam: float | None = None, eps: float | None = None) -> PropertyResult:
    """After ``t_after``, ``x_tilde`` stays in ``Omega_eps`` enlarged by the factor ``1 + tolerance``.

    ``lam`` and ``eps`` default to the run's parameters ``lambda`` and ``epsilon``. The measured
    value is ``max_i max_t |x_tilde_i| / (2^i lambda^(i-n+1) eps)``.
    """
    lam = float(run.parameters["lambda"]) if lam is None else float(lam)
    eps = float(run.parameters["epsilon"]) if eps is None else float(eps)
    names = sorted((k for k in run.names if k.startswith("x_tilde_")), key=lambda k: int(k.rsplit("_", 1)[1]))
    if not names:
        raise ModelError(f"trajectory {run.name!r} has no x_tilde_k signals to compare with Omega_eps")
    if t_after >= run.t[-1]:
        raise ModelError(f"t_after={t_after!r} must be before the end of the run (t = {run.t[-1]!r})")
    part = run.window(t_after)
    bounds = [float(b) for b in omega_eps_bounds(len(names), lam, eps)]
    worst = (-np.inf, "", np.nan)
    for name, half_width in zip(names, bounds):
        ratio = np.abs(np.asarray(part[name])) / half_width
        ratio = np.where(np.isfinite(ratio), ratio, np.inf)
        i = int(np.argmax(ratio))
        if ratio[i] > worst[0]:
            worst = (ratio[i], name, part.t[i])
    ratio, name, time = worst
    return _result("omega_eps", ratio, 1.0 + tolerance, time, name,
                   f"max |x_tilde_i| / (2^i lambda^(i-n+1) eps) after t = {t_after:g} s, half-widths "
                   f"{[f'{b:.3g}' for b in bounds]} (lambda={lam:g}, eps={eps:g}, tolerance {tolerance:g})")


def check_omega_eps_approach(run, *, t_after: float,
                             tolerance: float = DEFAULT_TOLERANCES["omega_eps_tolerance"],
                             shrink: float = DEFAULT_TOLERANCES["omega_eps_shrink"]) -> PropertyResult:
    """The finite-horizon consequence of ``x_tilde -> Omega_eps``: inside the enlarged set, or getting there.

    The papers claim convergence as ``t -> infinity`` (Barbalat's lemma), with no rate, and the
    convergence can be slow (theorem 2's ``beta_hat`` adapts from 0). So the window after ``t_after``
    is cut in two halves: the property holds when the second half's worst ratio to ``Omega_eps`` is
    within ``1 + tolerance``, or at least ``shrink`` (relative) below the first half's.
    """
    middle = (t_after + float(run.t[-1])) / 2.0
    first = check_omega_eps(run.window(float(run.t[0]), middle), t_after=t_after, tolerance=tolerance)
    second = check_omega_eps(run, t_after=middle, tolerance=tolerance)
    allowed = max(1.0 + tolerance, (1.0 - shrink) * first.measured)
    return _result("omega_eps_approach", second.measured, allowed, second.time, second.signal,
                   f"worst ratio to Omega_eps {first.measured:.3g} over [{t_after:g}, {middle:g}] s and "
                   f"{second.measured:.3g} after; inside 1 + {tolerance:g} or {shrink:.0%} smaller passes")


def check_claims(run, *, properties, t_after: float | None = None, gamma_inf: float | None = None,
                 h: float | None = None, tolerances=None) -> dict:
    """The properties ``properties`` along ``run``, as ``{name: PropertyResult}``.

    Parameters
    ----------
    run : Trajectory
    properties : sequence of str
        Which properties to check (a case's claimed ones: :func:`check_case`).
    t_after : float, optional
        The end of the transient for ``omega_eps`` (default: the last third of the run).
    gamma_inf, h : float, optional
        Sato's design values, needed by ``dissipation``.
    tolerances : dict, optional
        Overrides of :data:`DEFAULT_TOLERANCES`.
    """
    tol = {**DEFAULT_TOLERANCES, **(tolerances or {})}
    unknown = set(tol) - set(DEFAULT_TOLERANCES)
    if unknown:
        raise ModelError(f"tolerances names {sorted(unknown)}; known: {sorted(DEFAULT_TOLERANCES)}")
    t_after = run.t[0] + 2.0 * (run.t[-1] - run.t[0]) / 3.0 if t_after is None else t_after

    def dissipation():
        if gamma_inf is None or h is None:
            raise ModelError("the dissipation property needs gamma_inf and h: declare them in the case's "
                             "property_values")
        return check_dissipation(run, gamma_inf=gamma_inf, h=h, rtol=tol["dissipation_rtol"],
                                 atol=tol["dissipation_atol"])

    checks = {
        "bounded": lambda: check_bounded(run, bound=tol["bound"]),
        "in_sets": lambda: check_in_sets(run),
        "lyapunov": lambda: check_lyapunov_nonincreasing(run, rtol=tol["lyapunov_rtol"], atol=tol["lyapunov_atol"]),
        "dissipation": dissipation,
        "omega_eps": lambda: check_omega_eps(run, t_after=t_after, tolerance=tol["omega_eps_tolerance"]),
        "omega_eps_approach": lambda: check_omega_eps_approach(run, t_after=t_after,
                                                               tolerance=tol["omega_eps_tolerance"],
                                                               shrink=tol["omega_eps_shrink"]),
    }
    bad = [p for p in properties if p not in checks]
    if bad:
        raise ModelError(f"unknown properties {bad}; known: {sorted(checks)}")
    return {p: checks[p]() for p in properties}


def check_case(case, run, *, properties=None, t_after: float | None = None, tolerances=None) -> dict:
    """The properties ``case`` claims (or ``properties``) along ``run``, with the case's design values.

    Parameters
    ----------
    case : dzsym.derive.case.Case
    run : Trajectory
        A run of ``case.loop``.
    properties : sequence of str, optional
        A subset (or a variant such as ``omega_eps_approach``); the case's ``properties`` by default.
    """
    values = case.property_values
    return check_claims(run, properties=case.properties if properties is None else properties, t_after=t_after,
                        gamma_inf=values.get("gamma_inf"), h=values.get("h"), tolerances=tolerances)


#: ``omega_eps`` is reached only asymptotically: a run is checked against it on its last
#: :data:`OMEGA_WINDOW` seconds when it lasts at least :data:`OMEGA_MIN_T_FINAL` seconds (the
#: property tests' setting), and not at all on shorter runs.
OMEGA_MIN_T_FINAL = 10.0
OMEGA_WINDOW = 2.0


def check_run(case, run) -> dict:
    """The case's claimed properties on one finished run of ``dzsym simulate`` or ``dzsym sweep``.

    ``omega_eps`` is checked on the last :data:`OMEGA_WINDOW` seconds, inside ``Omega_eps``
    enlarged 2x, and only for runs of at least :data:`OMEGA_MIN_T_FINAL` seconds.
    """
    duration = float(run.t[-1] - run.t[0])
    wanted = [p for p in case.properties if p != "omega_eps" or duration >= OMEGA_MIN_T_FINAL]
    return check_case(case, run, properties=wanted, t_after=float(run.t[-1]) - OMEGA_WINDOW,
                      tolerances={"omega_eps_tolerance": 1.0})
