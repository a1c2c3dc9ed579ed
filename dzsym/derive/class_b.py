"""Class B (paper 000): pointwise signals, the error dynamics and the closed loop.

Notes
-----
With ``Phi = 1/m``, ``Psi = Phi Theta``, ``alpha = (x_d^(n) - Lambda_v^T x_tilde)/w - f0``,
``r = f + G^T Z_hat`` and ``Z = Z_hat + Z_tilde``::

    s' = w [ f^T Theta + Z^T G Theta + u - alpha ]
       = w m [ v - Phi alpha + Psi^T r + Z_tilde^T G Psi + Phi d(v) ]

and, for an observer ``Z_hat' = B Z_hat + a + L``, ``Z_tilde' = B Z_tilde - L``. Both are computed
here from the plant structure, not typed in, so a change of the observer shows in the proof.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.derive.class_a import DEAD_ZONE_SYMBOLS
from dzsym.derive.closed_loop import AdaptiveLaw, ClosedLoop, tracking_error, tracking_outputs, true_dead_zone
from dzsym.errors import ModelError
from dzsym.model.plants import PlantB

__all__ = ["ClassBSignals", "class_b_signals", "filtered_error_rate", "observer_error_rates",
           "class_b_closed_loop"]


@dataclass(frozen=True)
class ClassBSignals:
    """Pointwise values for class B.

    ``G`` and ``B`` are matrices of symbols (the values of ``G(x)`` and ``B(x)`` at the point)
    with the sparsity the structure declares; ``a`` the values of ``a(x)``; ``Z_hat`` the
    observer state; ``d`` the dead-zone disturbance.
    """

    s: sp.Symbol
    alpha: sp.Symbol
    r: tuple
    G: sp.ImmutableMatrix
    B: sp.ImmutableMatrix
    a: tuple
    Z_hat: tuple
    d: sp.Symbol

    @property
    def all(self) -> tuple:
        entries = [e for e in (*self.G, *self.B) if isinstance(e, sp.Symbol)]
        return (self.s, self.alpha, *self.r, *entries, *self.a, *self.Z_hat, self.d)


def class_b_signals(p: int, q: int, coupling: tuple, *, dense_G=False, full_B=False) -> ClassBSignals:
    """Signal symbols for ``p`` unmeasured states and ``q`` parameters.

    ``coupling[j]`` is the column of row j's nonzero in ``G``. ``dense_G`` and ``full_B`` drop the
    structure the proofs rely on (for the findings that show why it is needed).
    """
    if len(coupling) != p:
        raise ModelError(f"coupling={coupling!r} needs one column per unmeasured state (p={p})")

    def g_entry(j, k):
        if dense_G:
            return sp.Symbol(f"G_{j + 1}{k + 1}", real=True)
        return sp.Symbol(f"G_{j + 1}", real=True) if k == coupling[j] else sp.S.Zero

    def b_entry(i, j):
        if full_B:
            return sp.Symbol(f"B_{i + 1}{j + 1}", real=True)
        return sp.Symbol(f"B_{i + 1}", real=True) if i == j else sp.S.Zero

    return ClassBSignals(
        s=sp.Symbol("s", real=True),
        alpha=sp.Symbol("alpha", real=True),
        r=tuple(sp.Symbol(f"r_{i + 1}", real=True) for i in range(q)),
        G=sp.ImmutableMatrix(p, q, g_entry),
        B=sp.ImmutableMatrix(p, p, b_entry),
        a=tuple(sp.Symbol(f"a_{j + 1}", real=True) for j in range(p)),
        Z_hat=tuple(sp.Symbol(f"Zhat_{j + 1}", real=True) for j in range(p)),
        d=sp.Symbol("d", real=True),
    )


def filtered_error_rate(signals: ClassBSignals, Z_tilde, command, *, w, Phi, Psi) -> sp.Expr:
    """``s' = w [f^T Theta + Z^T G Theta + u - alpha]`` with ``u = v/Phi + d`` (``m = 1/Phi``)."""
    Theta = sp.Matrix(Psi) / Phi
    Z_hat = sp.Matrix(signals.Z_hat)
    f = sp.Matrix(signals.r) - signals.G.T * Z_hat
    Z = Z_hat + sp.Matrix(Z_tilde)
    u = command / Phi + signals.d
    bracket = (f.T * Theta)[0, 0] + (Z.T * signals.G * Theta)[0, 0] + u - signals.alpha
    return sp.expand(w * bracket)


def observer_error_rates(signals: ClassBSignals, Z_tilde, observer_rates) -> list:
    """``Z_tilde' = Z' - Z_hat'`` with ``Z' = B Z + a`` and ``Z = Z_hat + Z_tilde``."""
    Z = sp.Matrix(signals.Z_hat) + sp.Matrix(Z_tilde)
    plant_rate = signals.B * Z + sp.Matrix(signals.a)
    return [sp.expand(plant_rate[j] - observer_rates[j]) for j in range(len(Z_tilde))]


def class_b_closed_loop(
    law: AdaptiveLaw,
    example,
    signals: ClassBSignals,
    *,
    lam: sp.Symbol,
    eps: sp.Symbol,
    sign_values: dict,
    lyapunov_terms,
    design_values: dict,
    initial_estimates: dict,
    set_values: dict,
    unknowns: dict | None = None,
) -> ClosedLoop:
    """The closed loop of a class-B law on ``example``'s plant with the true dead zone.

    ``sign_values`` maps the law's ``sgn(Psi_i)`` symbols to the plant's known signs;
    ``lyapunov_terms(slope, Z_tilde)`` gives ``V``; ``set_values`` maps the projection-set
    symbols to numbers (they are parameters of the closed loop too). ``unknowns`` names the
    derivation's symbols for ``Phi``, ``Psi`` (a tuple), ``w`` and ``Z_tilde`` (a tuple): with it the
    loop's ``realization`` maps them (and ``d``) to the true values, for
    :func:`dzsym.derive.case.check_agreement`.
    """
    plant: PlantB = example.plant
    t, p = plant.time, len(plant.unmeasured)
    x = plant.states
    tracking = tracking_error(example.reference, t, x, lam)
    alpha_def = tracking.feedforward / plant.input_gain - plant.f0
    r_def = sp.Matrix(plant.f) + plant.G.T * sp.Matrix(signals.Z_hat)
    definitions = {signals.s: tracking.s, signals.alpha: alpha_def}
    definitions.update(dict(zip(signals.r, r_def)))
    for j in range(p):
        for k in range(len(plant.parameters)):
            if isinstance(signals.G[j, k], sp.Symbol):
                definitions[signals.G[j, k]] = plant.G[j, k]
        for k in range(p):
            if isinstance(signals.B[j, k], sp.Symbol):
                definitions[signals.B[j, k]] = plant.B[j, k]
        definitions[signals.a[j]] = plant.a[j]
    definitions.update(sign_values)

    def realize(expr):
        return sp.sympify(expr).xreplace(definitions)

    dead = true_dead_zone(example, DEAD_ZONE_SYMBOLS)
    m_r = DEAD_ZONE_SYMBOLS[2]
    command = realize(law.command)
    u = dead.apply(command)
    x_rate, z_rate = plant.rates(u)
    estimates = tuple(law.estimates)
    observers = tuple(law.observer)
    states = tuple(x) + tuple(plant.unmeasured) + observers + estimates
    rhs = (tuple(x_rate) + tuple(z_rate) + tuple(realize(r) for r in law.observer.values())
           + tuple(realize(r) for r in law.estimates.values()))

    defaults = {**{k: float(v) for k, v in design_values.items()},
                **{k: float(v) for k, v in set_values.items()},
                **dict(example.true_values), **dead.values}
    parameters = tuple(design_values) + tuple(set_values) + tuple(plant.parameters) + DEAD_ZONE_SYMBOLS

    Z_tilde = [z - zh for z, zh in zip(plant.unmeasured, observers)]
    outputs = tracking_outputs(tracking, command, u, eps)
    outputs["Phi_d"] = (u - m_r * command) / m_r
    for j, e in enumerate(Z_tilde):
        outputs[f"Ztilde_{j + 1}"] = e
    outputs["V"] = realize(lyapunov_terms(m_r, Z_tilde))
    realization = dict(definitions)
    if unknowns is not None:
        realization.update({unknowns["Phi"]: 1 / m_r, unknowns["w"]: plant.input_gain, signals.d: u - m_r * command})
        realization.update({psi: theta / m_r for psi, theta in zip(unknowns["Psi"], plant.parameters)})
        realization.update(dict(zip(unknowns["Z_tilde"], Z_tilde)))
    initial = (tuple(example.initial_state)
               + tuple(float(initial_estimates[e]) for e in observers)
               + tuple(float(initial_estimates[e]) for e in estimates))
    projection = {e: law.estimate_sets[e] for e in estimates if e in law.estimate_sets}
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
            "observer": {str(o): realize(r) for o, r in law.observer.items()},
            "adaptation": {str(e): realize(r) for e, r in law.estimates.items()},
        },
        command=dead.command,
        dead_zone=dead.expression,
        projection=projection,
        switching={"s": tracking.s, "v": command},
        realization=realization,
        dead_zone_parameters=DEAD_ZONE_SYMBOLS,
    )
