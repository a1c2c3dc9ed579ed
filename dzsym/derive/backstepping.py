"""Tuning-function backstepping of a strict-feedback plant with a dead zone at its input.

The plant (Krstic, Kanellakopoulos and Kokotovic 1995, ch. 4, with the dead zone of paper 001)::

    x_i' = x_{i+1} + theta^T phi_i(x_1, ..., x_i),   i < n
    x_n' = theta^T phi_n(x) + D(v),   D(v) = m v + d(v),   |d| <= rho,   m >= m_min

tracks ``y_d(t)`` with ``x_1``. Write ``r_j = y_d^(j)`` and, with ``alpha_0 = 0`` and ``tau_0 = 0``,

    z_i     = x_i - r_{i-1} - alpha_{i-1}
    w_i     = phi_i - sum_{k<i} d alpha_{i-1}/d x_k phi_k
    tau_i   = tau_{i-1} + w_i z_i                                            (the tuning functions)
    alpha_i = -z_{i-1} - c_i z_i - w_i^T thetahat + sum_{k<i} (d alpha_{i-1}/d x_k x_{k+1}
              + d alpha_{i-1}/d r_{k-1} r_k) + d alpha_{i-1}/d thetahat gamma tau_i
              + sum_{2<=k<i} d alpha_{k-1}/d thetahat gamma w_i z_k

and the law ``v = varrhohat (alpha_n + r_n) - k* sgn(z_n)``, ``thetahat' = gamma tau_n``,
``varrhohat' = -eta z_n (alpha_n + r_n)`` (``varrhohat`` estimates ``1/m``). Step ``k`` of the
proof has its own candidate ``V_k = sum_{i<=k} z_i^2/2 + |theta - thetahat|^2/(2 gamma)`` and the
identity (for any ``thetahat'``)

    V_k' = -sum_{i<=k} c_i z_i^2 + z_k z_{k+1} + sum_{2<=j<=k} z_j d alpha_{j-1}/d thetahat (gamma tau_k - thetahat')
           + (theta - thetahat)^T (tau_k - thetahat'/gamma)

and the last, with ``V_n = V_{n-1} + z_n^2/2 + m (varrhohat - 1/m)^2/(2 eta)``, gives
``V_n' <= -sum c_i z_i^2`` when ``k* >= rho/m_min``.

Every derivation is written in the error coordinates ``z`` (the map ``x -> z`` is triangular, so
``x_i = z_i + r_{i-1} + alpha_{i-1}(x_1..x_{i-1}, ...)`` substitutes forward): the candidates are
then sums of squares of states, and ``sgn(z_n)`` splits on a state. The loop's ``realization`` maps
each ``z_i`` back to the plant's states, so the agreement check compares every step's rates with
the loop's (:func:`dzsym.derive.case.check_agreement`); only the last step's candidate is the
loop's ``V``.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import sympy as sp

from dzsym.derive.closed_loop import AdaptiveLaw, ClosedLoop, true_dead_zone
from dzsym.derive.derivation import Assumption, Claim, Derivation
from dzsym.errors import ModelError

__all__ = [
    "BACKSTEPPING_SYMBOLS",
    "StrictFeedbackPlant",
    "TuningFunctionDesign",
    "backstepping_closed_loop",
    "backstepping_derivations",
    "tuning_function_design",
]

#: The derivation's unknown slope, the known bounds and the dead zone's ``d(v)`` at the point.
BACKSTEPPING_SYMBOLS = {"m": sp.Symbol("m", positive=True), "m_min": sp.Symbol("m_min", positive=True),
                        "rho": sp.Symbol("rho", positive=True), "d": sp.Symbol("d", real=True)}
_DEAD_ZONE = sp.symbols("b_r b_l m_r m_l", real=True)


@dataclass(frozen=True)
class StrictFeedbackPlant:
    """``x_i' = x_{i+1} + theta^T phi_i(x_1..x_i)``, ``x_n' = theta^T phi_n(x) + u``.

    Parameters
    ----------
    name : str
    states : tuple of Symbol
        ``x_1, ..., x_n``.
    unknowns : tuple of Symbol
        ``theta_1, ..., theta_p``.
    regressors : tuple of tuple of Expr
        ``phi_i``, one tuple of ``p`` expressions per state, ``phi_i`` in ``x_1..x_i`` only
        (polynomials, so that the virtual controls' derivatives are the provers' too).
    time : Symbol
    """

    name: str
    states: tuple
    unknowns: tuple
    regressors: tuple
    time: sp.Symbol

    def __post_init__(self):
        states, unknowns = tuple(self.states), tuple(self.unknowns)
        regressors = tuple(tuple(sp.sympify(e) for e in row) for row in self.regressors)
        if not states or len(regressors) != len(states):
            raise ModelError(f"plant {self.name!r}: regressors has {len(regressors)} rows for {len(states)} states")
        for i, row in enumerate(regressors):
            if len(row) != len(unknowns):
                raise ModelError(f"plant {self.name!r}: phi_{i + 1} has {len(row)} entries for {len(unknowns)} "
                                 "unknowns")
            later = set().union(*(e.free_symbols for e in row)) & set(states[i + 1:])
            if later:
                raise ModelError(f"plant {self.name!r}: phi_{i + 1} depends on {sorted(map(str, later))}, later "
                                 "states: the plant is not in strict-feedback form")
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "unknowns", unknowns)
        object.__setattr__(self, "regressors", regressors)

    def rates(self, u, theta=None) -> tuple:
        """``x'`` with input ``u`` and the unknowns ``theta`` (the plant's own symbols by default)."""
        theta = self.unknowns if theta is None else tuple(theta)
        n = len(self.states)
        out = []
        for i in range(n):
            regression = sum(t * p for t, p in zip(theta, self.regressors[i]))
            out.append((self.states[i + 1] if i < n - 1 else u) + regression)
        return tuple(out)


@dataclass(frozen=True)
class TuningFunctionDesign:
    """The design written once: the law and every step's pieces, in the plant's states.

    ``errors`` are the error-coordinate symbols ``z_i``, ``coordinates`` their values
    ``z_i(x, thetahat, r)``, ``inverse`` the plant's states in the ``z`` (``x_i(z, thetahat, r)``);
    ``alphas``, ``taus`` and ``ws`` are the virtual controls, tuning functions and regressors of each
    step; ``reference`` are ``r_0..r_n``; ``law`` the :class:`AdaptiveLaw` (command and update laws in
    ``x``, ``thetahat``, ``varrhohat`` and ``r``).
    """

    plant: StrictFeedbackPlant
    gains: tuple
    gamma: sp.Symbol
    eta: sp.Symbol
    k_star: sp.Symbol
    thetahat: tuple
    varrhohat: sp.Symbol
    reference: tuple
    errors: tuple
    coordinates: tuple
    inverse: dict
    alphas: tuple
    taus: tuple
    ws: tuple
    law: AdaptiveLaw

    def in_errors(self, expr) -> sp.Expr:
        """``expr`` (in the plant's states) in the error coordinates."""
        return sp.sympify(expr).xreplace(self.inverse)


def _gradient(expr, variables) -> tuple:
    return tuple(sp.diff(expr, v) for v in variables)


def tuning_function_design(plant: StrictFeedbackPlant, *, name: str, title: str, source: str, gains, gamma,
                           eta, k_star, thetahat=None, varrhohat=None) -> TuningFunctionDesign:
    """The virtual controls, tuning functions, error coordinates and law of the module notes."""
    x, p, n = plant.states, len(plant.unknowns), len(plant.states)
    gains = tuple(gains)
    if len(gains) != n:
        raise ModelError(f"{len(gains)} gains c_i for {n} steps")
    thetahat = tuple(thetahat) if thetahat is not None else tuple(
        sp.Symbol(f"thetahat_{j + 1}", real=True) for j in range(p))
    varrhohat = varrhohat if varrhohat is not None else sp.Symbol("varrhohat", real=True)
    r = tuple(sp.Symbol(f"r_{j}", real=True) for j in range(n + 1))
    z = tuple(sp.Symbol(f"z_{i + 1}", real=True) for i in range(n))
    alphas, taus, ws, coords = [], [], [], []
    alpha_prev, tau_prev = sp.Integer(0), (sp.Integer(0),) * p
    for i in range(n):
        zi = x[i] - r[i] - alpha_prev
        coords.append(zi)
        da_dx = _gradient(alpha_prev, x[:i])
        w = tuple(plant.regressors[i][j] - sum(da_dx[k] * plant.regressors[k][j] for k in range(i)) for j in range(p))
        tau = tuple(tau_prev[j] + w[j] * zi for j in range(p))
        da_dth = _gradient(alpha_prev, thetahat)
        alpha = (-(coords[i - 1] if i else 0) - gains[i] * zi - sum(wj * th for wj, th in zip(w, thetahat))
                 + sum(da_dx[k] * x[k + 1] + sp.diff(alpha_prev, r[k]) * r[k + 1] for k in range(i))
                 + sum(da_dth[j] * gamma * tau[j] for j in range(p))
                 + sum(sum(sp.diff(alphas[k - 1], thetahat[j]) * gamma * w[j] for j in range(p)) * coords[k]
                       for k in range(1, i)))
        alphas.append(alpha)
        taus.append(tau)
        ws.append(w)
        alpha_prev, tau_prev = alpha, tau
    command_bar = alphas[-1] + r[n]
    command = varrhohat * command_bar - k_star * sp.sign(coords[-1])
    estimates = {th: gamma * tau_prev[j] for j, th in enumerate(thetahat)}
    estimates[varrhohat] = -eta * coords[-1] * command_bar
    law = AdaptiveLaw(name=name, title=title, source=source, plant_class="strict-feedback", command=command,
                      estimates=estimates, design=(*gains, gamma, eta, k_star))
    inverse = {}
    for i in range(n):  # x_i = z_i + r_{i-1} + alpha_{i-1}, forward: alpha_{i-1} involves x_1..x_{i-1} only
        inverse[x[i]] = z[i] + r[i] + (alphas[i - 1].xreplace(inverse) if i else 0)
    return TuningFunctionDesign(plant, gains, gamma, eta, k_star, thetahat, varrhohat, r, z, tuple(coords),
                                inverse, tuple(alphas), tuple(taus), tuple(ws), law)


def _step_rates(design: TuningFunctionDesign, law: AdaptiveLaw) -> dict:
    """``{z_i: z_i'}`` and the estimates' rates, in the error coordinates, along the plant with ``law``."""
    plant, m, d = design.plant, BACKSTEPPING_SYMBOLS["m"], BACKSTEPPING_SYMBOLS["d"]
    x, r = plant.states, design.reference
    x_rates = dict(zip(x, plant.rates(m * law.command + d)))
    moving = {**x_rates, **law.estimates, **{r[j]: r[j + 1] for j in range(len(r) - 1)}}
    rates = {}
    for zi, coordinate in zip(design.errors, design.coordinates):
        along = sum(sp.diff(coordinate, v) * rate for v, rate in moving.items())
        rates[zi] = sp.expand(design.in_errors(along))
    for estimate, rate in law.estimates.items():
        rates[estimate] = sp.expand(design.in_errors(rate))
    return rates


def backstepping_derivations(design: TuningFunctionDesign, law: AdaptiveLaw | None = None, *, claim_ids=None,
                             final_statement: str = "") -> tuple:
    """Every step's derivation: step ``k`` with its candidate ``V_k`` and the identity of the module notes,
    the last with ``V_n`` and ``V_n' <= -sum c_i z_i^2`` under the dead zone's bounds and the robust gain.

    ``law`` is the law to prove (the design's own by default; a mutant's); the step identities are the
    design's, so an edit of the law that a step's identity does not allow is refuted there. ``claim_ids``
    names the claims (``("B1", "B2")``: one per step).
    """
    law = design.law if law is None else law
    plant, n = design.plant, len(design.plant.states)
    m, m_min, rho, d = (BACKSTEPPING_SYMBOLS[k] for k in ("m", "m_min", "rho", "d"))
    ids = tuple(claim_ids) if claim_ids is not None else tuple(f"B{k + 1}" for k in range(n))
    rates = _step_rates(design, law)
    theta_tilde = tuple(t - th for t, th in zip(plant.unknowns, design.thetahat))
    adaptation = sum(tt**2 for tt in theta_tilde) / (2 * design.gamma)
    z, gamma = design.errors, design.gamma
    design_symbols = (*design.gains, design.gamma, design.eta, design.k_star, m_min, rho)
    hypotheses = (Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho"),
                  Assumption("slope bound", m >= m_min, "m >= m_min"),
                  Assumption("robust gain", design.k_star >= rho / m_min, "k* >= rho/m_min"))
    derivations = []
    for k in range(n):
        last = k == n - 1
        lyapunov = sum(zi**2 for zi in z[:k + 1]) / 2 + adaptation
        states = (*z[:k + 1], *design.thetahat)
        dynamics = {s: rates[s] for s in states}
        dissipation = -sum(c * zi**2 for c, zi in zip(design.gains[:k + 1], z[:k + 1]))
        if last:
            lyapunov += m * (design.varrhohat - 1 / m) ** 2 / (2 * design.eta)
            dynamics[design.varrhohat] = rates[design.varrhohat]
            bound, statement = dissipation, final_statement or f"V_{n}' <= -sum c_i z_i^2 (tuning functions)"
            claims = (Claim(ids[k], bound, statement),)
            used_hypotheses = hypotheses
        else:
            thetahat_rate = tuple(sp.sympify(law.estimates[th]) for th in design.thetahat)
            tau = design.taus[k]
            cross = sum(
                design.in_errors(design.coordinates[j] * sum(
                    sp.diff(design.alphas[j - 1], design.thetahat[q]) * (gamma * tau[q] - thetahat_rate[q])
                    for q in range(len(tau))))
                for j in range(1, k + 1))
            bound = (dissipation + z[k] * z[k + 1] + sp.expand(cross)
                     + sum(tt * design.in_errors(tq - rq / gamma) for tt, tq, rq in zip(theta_tilde, tau, thetahat_rate)))
            claims = (Claim(ids[k], bound, f"step {k + 1}: V_{k + 1}' = -sum_(i<={k + 1}) c_i z_i^2 + "
                            f"z_{k + 1} z_{k + 2} + (theta - thetahat)^T (tau_{k + 1} - thetahat'/gamma) + ..."),)
            used_hypotheses = ()
        everything = set().union(*(sp.sympify(e).free_symbols for e in (*dynamics.values(), lyapunov, bound)))
        signals = tuple(sorted(everything - set(states) - set(plant.unknowns) - {m} - set(design_symbols),
                               key=str))
        derivations.append(Derivation(
            name=f"{law.name}_step{k + 1}" if not last else law.name,
            title=f"{law.title}: step {k + 1}" if not last else law.title, source=law.source,
            dynamics=dynamics, lyapunov=lyapunov, signals=signals, unknowns=(*plant.unknowns, m),
            design=design_symbols, hypotheses=used_hypotheses, claims=claims, loop_candidate=last,
        ))
    return tuple(derivations)


def backstepping_closed_loop(design: TuningFunctionDesign, law: AdaptiveLaw | None = None, *, reference,
                             true_values: dict, dead_zone, design_values: dict, initial_state, initial_estimates: dict,
                             time=None) -> ClosedLoop:
    """The closed loop in the plant's states with the true dead zone ``dead_zone`` (a
    :class:`~dzsym.model.deadzone.DeadZone`), the reference ``y_d(t)`` and the law (the design's own by
    default), with the realization of every step's symbols (``z_i``, ``r_j``, ``m``, ``d``)."""
    law = design.law if law is None else law
    plant, n = design.plant, len(design.plant.states)
    t = plant.time if time is None else time
    m, d = BACKSTEPPING_SYMBOLS["m"], BACKSTEPPING_SYMBOLS["d"]
    references = {design.reference[j]: sp.diff(reference, t, j) for j in range(n + 1)}

    dead = true_dead_zone(SimpleNamespace(dead_zone=dead_zone), _DEAD_ZONE)
    m_r = _DEAD_ZONE[2]
    command = sp.sympify(law.command).xreplace(references)
    u = dead.apply(command)
    estimates = tuple(law.estimates)
    states = (*plant.states, *estimates)
    rhs = (*plant.rates(u), *(sp.sympify(rate).xreplace(references) for rate in law.estimates.values()))
    parameters = (*design_values, *plant.unknowns, *_DEAD_ZONE)
    defaults = {**{k: float(v) for k, v in design_values.items()}, **{k: float(v) for k, v in true_values.items()},
                **dead.values}
    errors = {zi: coordinate.xreplace(references) for zi, coordinate in zip(design.errors, design.coordinates)}
    theta_tilde = [tr - th for tr, th in zip(plant.unknowns, design.thetahat)]
    lyapunov = (sum(e**2 for e in errors.values()) / 2 + sum(tt**2 for tt in theta_tilde) / (2 * design.gamma)
                + m_r * (design.varrhohat - 1 / m_r) ** 2 / (2 * design.eta))
    outputs = {"x_tilde_1": plant.states[0] - reference, "x_d": reference,
               **{str(zi): e for zi, e in errors.items()}, "v": command, "u": u,
               "d_over_m": (u - m_r * command) / m_r, "V": lyapunov}
    realization = {**errors, **references, m: m_r, d: u - m_r * command}
    initial = (*(float(v) for v in initial_state), *(float(initial_estimates[e]) for e in estimates))
    return ClosedLoop(
        name=law.name, time=t, states=states, rhs=rhs, parameters=parameters, defaults=defaults,
        initial_state=initial, outputs=outputs,
        laws={"controller": {"v": command}, "adaptation": {str(e): rate for e, rate in zip(estimates, rhs[n:])}},
        command=dead.command, dead_zone=dead.expression, switching={"z_n": errors[design.errors[-1]], "v": command},
        realization=realization, dead_zone_parameters=_DEAD_ZONE,
    )
