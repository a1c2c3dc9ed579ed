"""A first-order plant with a dead zone and a robust adaptive law, through every stage of dzsym (docs/TOUR.md).

    plant   x' = a sin(x) + b u,   u = D(v) = m v + d(v),   |d| <= rho,   m in [m_min, m_max]
    law     v = -k_d s + phihat u_fd + thetahat Y - k* sat(s/eps),   s = x - x_d,   u_fd = x_d'
            thetahat' = -gamma Y s_eps,   phihat' = -eta u_fd s_eps,   Y = -sin(x)
    V       s_eps^2/(2 b m) + (thetahat - a/(b m))^2/(2 gamma) + (phihat - 1/(b m))^2/(2 eta)
    claims  F1: V' <= -k_d s_eps^2 when k* >= rho/m_min; F1-no-gain: without that gain, refuted.

The plant is class A of order 1 (``x' + a Y = b u``), so the law is written once, in signal symbols,
and dzsym's class-A builders make both the pointwise derivation the provers decide and the closed
loop that is generated, simulated and swept.
"""

from dataclasses import replace

import sympy as sp

from dzsym import (
    AdaptiveLaw,
    Assumption,
    Case,
    Claim,
    DeadZone,
    DeadZoneBounds,
    Derivation,
    Dissipation,
    Example,
    Horizons,
    PlantA,
    adaptive_lyapunov,
    check_plant_linear_part,
    check_robust_gain,
    class_a_closed_loop,
    class_a_dynamics,
    class_a_signals,
    sat,
    tuning_error,
)

# -- the plant, with the numbers a simulation uses (the controller never sees a or b) -------------
t, x = sp.symbols("t x", real=True)
a = sp.Symbol("a", real=True)
b = sp.Symbol("b", positive=True)
PLANT = PlantA("first_order", states=(x,), coefficients=(a,), regressors=(-sp.sin(x),), gain=b, time=t)
EXAMPLE = Example(
    name="first_order", source="docs/TOUR.md", plant=PLANT,
    true_values={a: 1.5, b: 2.0},
    dead_zone=DeadZone(b_r=0.4, b_l=-0.3, m_r=1.1),
    bounds=DeadZoneBounds(b_r=(0.1, 0.5), b_l=(-0.5, -0.1), m=(0.8, 1.2)),
    reference=sp.sin(t), initial_state=(0.5,),
    state_box={"x": (-1.0, 1.0)},
    horizons=Horizons(dt=1e-4, t_final=5.0, check=1.0),
)

# -- the law, written once in signal symbols --------------------------------------------------------
SIGNALS = class_a_signals(1)
s, u_fd, (Y,), d = SIGNALS.s, SIGNALS.u_fd, SIGNALS.Y, SIGNALS.d
k_d, gamma, eta, eps, k_star, lam = sp.symbols("k_d gamma eta epsilon k_star lambda", positive=True)
thetahat, phihat = sp.symbols("thetahat phihat", real=True)
s_eps = tuning_error(s, eps)

LAW = AdaptiveLaw(
    name="first_order", title="Robust adaptive law for a first-order plant with a dead zone",
    source="docs/TOUR.md", plant_class="A",
    command=-k_d * s + phihat * u_fd + thetahat * Y - k_star * sat(s / eps),
    estimates={thetahat: -gamma * Y * s_eps, phihat: -eta * u_fd * s_eps},
    design=(k_d, gamma, eta, eps, k_star, lam),
)
DESIGN_VALUES = {k_d: 4.0, gamma: 1.0, eta: 1.0, eps: 0.05, k_star: 1.0, lam: 1.0}

m, m_min, m_max, rho = sp.symbols("m m_min m_max rho", positive=True)


def lyapunov(slope):
    return adaptive_lyapunov(PLANT, s_eps, (thetahat,), phihat, gamma, eta, slope)


def derivation(law=LAW):
    return Derivation(
        name="first_order", title=law.title, source=law.source,
        dynamics=class_a_dynamics(law, PLANT, SIGNALS, m),
        lyapunov=lyapunov(m),
        signals=SIGNALS.all, unknowns=(a, b, m), design=(k_d, gamma, eta, eps, k_star, m_min, m_max, rho),
        hypotheses=(Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho"),
                    Assumption("slope bounds", sp.And(m_min <= m, m <= m_max), "m in [m_min, m_max]"),
                    Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min")),
        claims=(Claim("F1", -k_d * s_eps**2, "V' <= -k_d s_eps^2"),
                Claim("F1-no-gain", -k_d * s_eps**2, "without the robust gain", expect="refuted",
                      without=("robust gain",))),
    )


def closed_loop(law=LAW):
    return class_a_closed_loop(law, EXAMPLE, SIGNALS, lam=lam, eps=eps, lyapunov_terms=lyapunov, slope=m,
                               design_values=DESIGN_VALUES, initial_estimates={thetahat: 0.0, phihat: 0.5})


def rebuild(law):
    """The case built from another law: ``dzsym mutate`` edits the law once and both stages see it."""
    return replace(CASE, derivations=(derivation(law),), loop=closed_loop(law), law=law)


CASE = Case(
    name="first_order", title=LAW.title, source=LAW.source,
    derivations=(derivation(),),
    loop=closed_loop(),
    bounds=EXAMPLE.bounds, state_box=EXAMPLE.state_box, horizons=EXAMPLE.horizons,
    properties=("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate"),
    dissipation=Dissipation(rates=(("k_d", "s_eps"),), claim="F1: V' <= -k_d s_eps^2"),
    design_conditions=lambda: [check_robust_gain(DESIGN_VALUES[k_star], EXAMPLE.bounds),
                               check_plant_linear_part(EXAMPLE)],
    hypothesis_values=EXAMPLE.bounds.named_values(),
    law=LAW,
    rebuild=rebuild,
)
