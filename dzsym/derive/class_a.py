"""Class A (paper 001): pointwise signals, the filtered-error dynamics and the closed loop.

Notes
-----
Paper 001 eq. (8): ``s' = Lambda_v^T x_tilde + x^(n) - x_d^(n) = x^(n) - u_fd`` with
``u_fd = x_d^(n) - Lambda_v^T x_tilde`` and ``x^(n) = -sum a_i Y_i + b u``, ``u = m v + d(v)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.derive.closed_loop import AdaptiveLaw, ClosedLoop, tracking_error, tracking_outputs, true_dead_zone
from dzsym.errors import ModelError
from dzsym.model.plants import PlantA

__all__ = ["ClassASignals", "class_a_signals", "filtered_error_rate", "adaptive_lyapunov", "class_a_closed_loop",
           "DEAD_ZONE_SYMBOLS"]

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
    extra_outputs=None,
) -> ClosedLoop:
    """The closed loop of a class-A law on ``example``'s plant, with the true dead zone.

    ``lyapunov_terms(true_slope)`` returns ``V`` in pointwise symbols and true parameters (used for
    the ``V`` output); ``design_values`` maps the law's design symbols to numbers.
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
    )
