"""A pendulum with a dead zone, written with sin directly: its energy as V and a tanh robust adaptive law.

    plant   x1' = x2,   x2' = -a sin(x1) - c x2 + b u,   u = D(v) = m v + d(v),   |d| <= rho
            (a = g/l, c the unknown friction; m in [m_min, m_max])
    law     v = -k x2 + thetahat x2 - k* tanh(x2/eps),   thetahat' = -gamma x2^2
    V       ((a (1 - cos x1) + x2^2/2)/(b m) + (thetahat - c/(b m))^2/(2 gamma)
    claims  P1: V' <= -k x2^2 + 0.2785 k* eps when k* >= rho/m_min (Polycarpou and Ioannou's lemma);
            P1-no-gain: without that gain, refuted.

The energy ``1 - cos x1`` and the robust term ``tanh(x2/eps)`` are written as they are: the provers
take them with the facts of dzsym.model.smooth (``cos <= 1``, ``|a| - a tanh a <= 0.2785``), the
generated C and the simulation use the real functions, and the ``bounded`` property reads the level
sets of V through the lower bound ``1 - cos x1 >= 0``. The plant is not of class A's tracking form
with this V (the energy is not a function of the filtered error), so the derivation and the loop are
written here, from one law (``command``, ``estimates``), and dzsym checks on load that the
derivation's rates are the loop's.
"""

import sympy as sp

from dzsym import (
    Assumption,
    Case,
    Claim,
    ClosedLoop,
    DeadZone,
    DeadZoneBounds,
    Derivation,
    Dissipation,
    Example,
    Horizons,
    PlantA,
    check_robust_gain,
)
from dzsym.derive.class_a import DEAD_ZONE_SYMBOLS
from dzsym.derive.closed_loop import true_dead_zone
from dzsym.model.smooth import POLYCARPOU_IOANNOU

t, x1, x2, thetahat = sp.symbols("t x1 x2 thetahat", real=True)
a, b, c = sp.symbols("a b c", positive=True)  # g/l, the input gain, the friction (unknown to the law)
PLANT = PlantA("pendulum", states=(x1, x2), coefficients=(a, c), regressors=(sp.sin(x1), x2), gain=b, time=t)
EXAMPLE = Example(
    name="pendulum_energy", source="docs/examples/pendulum_energy.py", plant=PLANT,
    true_values={a: 9.81, c: 0.5, b: 1.0},
    dead_zone=DeadZone(b_r=0.4, b_l=-0.3, m_r=1.1),
    bounds=DeadZoneBounds(b_r=(0.1, 0.5), b_l=(-0.5, -0.1), m=(0.8, 1.2)),
    reference=sp.S.Zero, initial_state=(1.0, 0.0),
    state_box={"x1": (-1.5, 1.5), "x2": (-1.0, 1.0)},
    horizons=Horizons(dt=1e-3, t_final=5.0, check=1.0),
)

# -- the law, written once -------------------------------------------------------------------------
k, gamma, k_star, eps = sp.symbols("k gamma k_star epsilon", positive=True)
COMMAND = -k * x2 + thetahat * x2 - k_star * sp.tanh(x2 / eps)
ESTIMATES = {thetahat: -gamma * x2**2}
DESIGN_VALUES = {k: 2.0, gamma: 1.0, k_star: 1.0, eps: 0.05}

d = sp.Symbol("d", real=True)  # the dead zone's d(v) at this point
m, m_min, m_max, rho = sp.symbols("m m_min m_max rho", positive=True)


def lyapunov(slope):
    """The energy over ``b m`` and the estimate's error: written once, for the proof (``m``) and the run (``m_r``)."""
    return (a * (1 - sp.cos(x1)) + x2**2 / 2) / (b * slope) + (thetahat - c / (b * slope))**2 / (2 * gamma)


def derivation():
    rates = {x1: x2, x2: PLANT.highest_derivative(m * COMMAND + d), **ESTIMATES}
    kappa = POLYCARPOU_IOANNOU
    return Derivation(
        name="pendulum_energy", title="Pendulum with a dead zone: energy V and a tanh robust adaptive law",
        source="docs/examples/pendulum_energy.py", dynamics=rates, lyapunov=lyapunov(m), signals=(d,),
        unknowns=(a, b, c, m), design=(k, gamma, k_star, eps, m_min, m_max, rho),
        hypotheses=(Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho"),
                    Assumption("slope bounds", sp.And(m_min <= m, m <= m_max), "m in [m_min, m_max]"),
                    Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min")),
        claims=(Claim("P1", -k * x2**2 + kappa * k_star * eps, "V' <= -k x2^2 + 0.2785 k* eps"),
                Claim("P1-no-gain", -k * x2**2 + kappa * k_star * eps, "without the robust gain", expect="refuted",
                      without=("robust gain",))),
    )


def closed_loop():
    dead = true_dead_zone(EXAMPLE, DEAD_ZONE_SYMBOLS)
    m_r = DEAD_ZONE_SYMBOLS[2]
    u = dead.apply(COMMAND)
    states = (x1, x2, *ESTIMATES)
    return ClosedLoop(
        name="pendulum_energy", time=t, states=states, rhs=(*PLANT.rates(u), *ESTIMATES.values()),
        parameters=(*DESIGN_VALUES, a, c, b, *DEAD_ZONE_SYMBOLS),
        defaults={**DESIGN_VALUES, **EXAMPLE.true_values, **dead.values},
        initial_state=(*EXAMPLE.initial_state, 0.0),
        outputs={"x1": x1, "x2": x2, "v": COMMAND, "u": u, "V": lyapunov(m_r),
                 # The claim's constant supply 0.2785 k* eps, as gain^2 signal^2 with gain 1.
                 "robust_margin": sp.sqrt(POLYCARPOU_IOANNOU * k_star * eps)},
        laws={"controller": {"v": COMMAND}, "adaptation": {str(e): r for e, r in ESTIMATES.items()}},
        command=dead.command, dead_zone=dead.expression, switching={"v": COMMAND},
        realization={m: m_r, d: u - m_r * COMMAND}, dead_zone_parameters=DEAD_ZONE_SYMBOLS,
    )


CASE = Case(
    name="pendulum_energy", title="Pendulum with a dead zone: energy V and a tanh robust adaptive law",
    source="docs/examples/pendulum_energy.py", derivations=(derivation(),), loop=closed_loop(),
    bounds=EXAMPLE.bounds, state_box=EXAMPLE.state_box, horizons=EXAMPLE.horizons,
    properties=("bounded", "dissipation", "energy", "rate"),
    dissipation=Dissipation(rates=(("k", "x2"),), supply=("unit", "robust_margin"),
                            claim="P1: V' <= -k x2^2 + 0.2785 k* eps"),
    property_values={"unit": 1.0},
    design_conditions=lambda: [check_robust_gain(DESIGN_VALUES[k_star], EXAMPLE.bounds)],
    hypothesis_values=EXAMPLE.bounds.named_values(),
)
