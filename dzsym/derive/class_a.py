"""Class A (paper 001): pointwise signals, the filtered-error dynamics and the closed loop.

Notes
-----
Paper 001 eq. (8): ``s' = Lambda_v^T x_tilde + x^(n) - x_d^(n) = x^(n) - u_fd`` with
``u_fd = x_d^(n) - Lambda_v^T x_tilde`` and ``x^(n) = -sum a_i Y_i + b u``, ``u = m v + d(v)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.derive.case import Preset
from dzsym.derive.closed_loop import AdaptiveLaw, ClosedLoop, tracking_error, tracking_outputs, true_dead_zone
from dzsym.errors import ModelError
from dzsym.model.plants import PlantA

__all__ = ["ClassASignals", "class_a_signals", "filtered_error_rate", "class_a_dynamics", "adaptive_lyapunov",
           "class_a_closed_loop", "initial_estimate_presets", "DEAD_ZONE_SYMBOLS"]

#: The true dead zone's parameters as closed-loop parameters.
DEAD_ZONE_SYMBOLS = sp.symbols("b_r b_l m_r m_l", real=True)


@dataclass(frozen=True)
class ClassASignals:
    """Pointwise values: ``s``, ``u_fd``, the regressors ``Y_i`` and the dead-zone disturbance ``d``."""

    s: sp.Symbol
    u_fd: sp.Symbol
    Y: tuple
    d: sp.Symbol

    @property
    def all(self) -> tuple:
        return (self.s, self.u_fd, *self.Y, self.d)

    def __iter__(self):
        """``s, u_fd, Y, d = signals`` (``Y`` the tuple of regressor symbols)."""
        return iter((self.s, self.u_fd, self.Y, self.d))


def class_a_signals(count: int) -> ClassASignals:
    """The pointwise signal symbols for a plant with ``count`` regressors."""
    return ClassASignals(
        s=sp.Symbol("s", real=True),
        u_fd=sp.Symbol("u_fd", real=True),
        Y=tuple(sp.Symbol(f"Y_{i + 1}", real=True) for i in range(count)),
        d=sp.Symbol("d", real=True),
    )


def filtered_error_rate(plant: PlantA, signals: ClassASignals, command, slope) -> sp.Expr:
    """``s' = -sum a_i Y_i + b (m v + d) - u_fd`` in pointwise symbols."""
    if len(signals.Y) != len(plant.coefficients):
        raise ModelError(f"{len(signals.Y)} regressor signals for {len(plant.coefficients)} coefficients")
    regression = sum(a * y for a, y in zip(plant.coefficients, signals.Y))
    return -regression + plant.gain * (slope * command + signals.d) - signals.u_fd


def class_a_dynamics(law: AdaptiveLaw, plant: PlantA, signals: ClassASignals, slope) -> dict:
    """The pointwise rates a class-A law's derivation is proved with: ``s'`` and every update law.

    ``slope`` is the derivation's symbol for the unknown dead-zone slope ``m``.
    """
    return {signals.s: filtered_error_rate(plant, signals, law.command, slope), **law.estimates}


def adaptive_lyapunov(plant: PlantA, error, theta_hat, phi_hat, gamma, eta, slope) -> sp.Expr:
    """``error^2/(2 b m) + |theta_hat - theta|^2/(2 gamma) + (phi_hat - phi)^2/(2 eta)`` (paper 001 eq. 19).

    ``theta = a/(b m)`` and ``phi = 1/(b m)``; ``error`` is ``s`` (law S) or ``s_eps`` (law W).
    """
    b = plant.gain
    theta = [a / (b * slope) for a in plant.coefficients]
    phi = 1 / (b * slope)
    return (
        error**2 / (2 * b * slope)
        + sum((th - tr) ** 2 for th, tr in zip(theta_hat, theta)) / (2 * gamma)
        + (phi_hat - phi) ** 2 / (2 * eta)
    )


def class_a_closed_loop(
    law: AdaptiveLaw,
    example,
    signals: ClassASignals,
    *,
    lam: sp.Symbol,
    eps: sp.Symbol | None,
    lyapunov_terms,
    design_values: dict,
    initial_estimates: dict,
    slope: sp.Symbol | None = None,
    extra_outputs=None,
) -> ClosedLoop:
    """The closed loop of a class-A law on ``example``'s plant, with the true dead zone.

    Parameters
    ----------
    law : AdaptiveLaw
        The law, written once in pointwise signal symbols.
    example : Example
        The plant with its true values, dead zone, reference and initial state.
    signals : ClassASignals
    lam, eps : Symbol
        The filter pole and the boundary-layer width (``None`` for a law without ``s_eps``).
    lyapunov_terms : callable
        ``lyapunov_terms(true_slope)`` returns ``V`` in pointwise symbols and true parameters (the
        ``V`` output); the derivation calls the same function with its unknown slope.
    design_values : dict
        ``{design symbol: number}``, the law's design values, stated once.
    initial_estimates : dict
        ``{estimate: number}``.
    slope : Symbol, optional
        The derivation's unknown slope ``m``; with it the loop's ``realization`` maps ``m`` to the
        true slope and ``d`` to ``D(v) - m v``, for :func:`dzsym.derive.case.check_agreement`.
    extra_outputs : dict, optional
        Further named outputs in pointwise symbols.
    """
    plant: PlantA = example.plant
    t = plant.time
    x = plant.states
    tracking = tracking_error(example.reference, t, x, lam)
    definitions = {signals.s: tracking.s, signals.u_fd: tracking.feedforward}
    definitions.update(dict(zip(signals.Y, plant.regressors)))

    def realize(expr):
        return sp.sympify(expr).xreplace(definitions)

    dead = true_dead_zone(example, DEAD_ZONE_SYMBOLS)
    m_r = DEAD_ZONE_SYMBOLS[2]
    command = realize(law.command)
    u = dead.apply(command)
    estimates = tuple(law.estimates)
    states = tuple(x) + estimates
    rhs = tuple(plant.rates(u)) + tuple(realize(rate) for rate in law.estimates.values())

    defaults = {**{k: float(v) for k, v in design_values.items()}, **dict(example.true_values), **dead.values}
    parameters = tuple(design_values) + tuple(plant.coefficients) + (plant.gain,) + DEAD_ZONE_SYMBOLS

    outputs = tracking_outputs(tracking, command, u, eps)
    # d(v)/m = (u - m v)/m for the (equal-slope) true dead zone: the disturbance the laws fight.
    outputs["d_over_m"] = (u - m_r * command) / m_r
    outputs["V"] = realize(lyapunov_terms(m_r))
    for name, expr in (extra_outputs or {}).items():
        outputs[name] = realize(expr)
    realization = dict(definitions)
    if slope is not None:
        realization.update({slope: m_r, signals.d: u - m_r * command})
    initial = tuple(example.initial_state) + tuple(float(initial_estimates[e]) for e in estimates)
    return ClosedLoop(
        name=law.name,
        time=t,
        states=states,
        rhs=rhs,
        parameters=parameters,
        defaults=defaults,
        initial_state=initial,
        outputs=outputs,
        laws={
            "controller": {"v": command},
            "adaptation": {str(e): realize(r) for e, r in law.estimates.items()},
        },
        command=dead.command,
        dead_zone=dead.expression,
        switching={"s": tracking.s, "v": command},
        realization=realization,
        dead_zone_parameters=DEAD_ZONE_SYMBOLS,
    )


def initial_estimate_presets(law: AdaptiveLaw, example) -> dict:
    """``{case: Preset}``: every estimate starting at the example's value for that case (paper 001's two cases)."""
    return {case: Preset(initial_state={str(e): float(value) for e in law.estimates}, description=case)
            for case, value in example.initial_estimates.items()}
