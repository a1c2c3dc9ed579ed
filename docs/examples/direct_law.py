"""A law on a plant of neither class A nor class B, written directly: derivation and closed loop (docs/TOUR.md).

    plant   x' = a x + g(x) u,   g(x) = 1 + x^2/2 (known),   u = D(v) = m v + d(v),   |d| <= rho
    law     v = (-k_d s - thetahat x + phihat x_d')/g(x) - k* sat(s/eps),   s = x - x_d
            thetahat' = gamma x s_eps,   phihat' = -eta x_d' s_eps
    V       s_eps^2/(2 m) + (thetahat - a/m)^2/(2 gamma) + (phihat - 1/m)^2/(2 eta)
    claim   D1: V' <= -k_d s_eps^2 when k* >= rho/m_min

The input gain g(x) depends on the state, so neither class builder applies: the pointwise derivation
(for the provers) and the closed loop (for code generation and simulation) are written by hand, and
the loop's ``realization`` says what each derivation symbol is in the loop. dzsym checks the two
agree when it loads this file (:func:`dzsym.check_agreement`): retype a sign in one and it refuses.
"""

import sympy as sp

from dzsym import (
    Assumption,
    Case,
    Claim,
    ClosedLoop,
    DeadZoneBounds,
    Derivation,
    Dissipation,
    Horizons,
    dead_zone,
    sat,
    tuning_error,
)

# -- the symbols: signals are the values at the current point, as the provers see them -------------
t, x, thetahat, phihat = sp.symbols("t x thetahat phihat", real=True)
s, x_d_rate, d = sp.symbols("s xdot_d d", real=True)          # s, x_d'(t) and d(v) at the point
g = sp.Symbol("g", positive=True)                               # g(x) at the point
a = sp.Symbol("a", real=True)
m, m_min, rho = sp.symbols("m m_min rho", positive=True)
k_d, gamma, eta, eps, k_star = sp.symbols("k_d gamma eta epsilon k_star", positive=True)
s_eps = tuning_error(s, eps)


def command(s, x, x_d_rate, g):
    """The law, written once: both the derivation and the loop call it."""
    return (-k_d * s - thetahat * x + phihat * x_d_rate) / g - k_star * sat(s / eps)


def updates(s, x, x_d_rate):
    s_eps = tuning_error(s, eps)
    return {thetahat: gamma * x * s_eps, phihat: -eta * x_d_rate * s_eps}


def lyapunov(s, slope):
    s_eps = tuning_error(s, eps)
    return s_eps**2 / (2 * slope) + (thetahat - a / slope) ** 2 / (2 * gamma) + (phihat - 1 / slope) ** 2 / (2 * eta)


DERIVATION = Derivation(
    name="direct_law", title="Adaptive law for x' = a x + g(x) u with a dead zone", source="docs/TOUR.md",
    dynamics={s: a * x + g * (m * command(s, x, x_d_rate, g) + d) - x_d_rate, **updates(s, x, x_d_rate)},
    lyapunov=lyapunov(s, m),
    signals=(x, x_d_rate, g, d), unknowns=(a, m), design=(k_d, gamma, eta, eps, k_star, m_min, rho),
    hypotheses=(Assumption("disturbance bound", sp.Abs(d) <= rho), Assumption("slope bound", m >= m_min),
                Assumption("robust gain", k_star >= rho / m_min)),
    claims=(Claim("D1", -k_d * s_eps**2, "V' <= -k_d s_eps^2"),),
)

# -- the closed loop in the plant's coordinates, with the true dead zone ----------------------------
b_r, b_l, m_r, m_l = sp.symbols("b_r b_l m_r m_l", real=True)
v_in = sp.Symbol("v", real=True)
x_d = sp.sin(t)
error, reference_rate, gain = x - x_d, sp.diff(x_d, t), 1 + x**2 / 2
v = command(error, x, reference_rate, gain)
u = dead_zone(v_in, b_r, b_l, m_r, m_l).xreplace({v_in: v})
rates = updates(error, x, reference_rate)

LOOP = ClosedLoop(
    name="direct_law", time=t, states=(x, thetahat, phihat),
    rhs=(a * x + gain * u, rates[thetahat], rates[phihat]),
    parameters=(k_d, gamma, eta, eps, k_star, a, b_r, b_l, m_r, m_l),
    defaults={k_d: 3.0, gamma: 1.0, eta: 1.0, eps: 0.05, k_star: 1.0, a: 0.8,
              b_r: 0.4, b_l: -0.3, m_r: 1.1, m_l: 1.1},
    initial_state=(0.5, 0.0, 0.5),
    outputs={"x_tilde_1": error, "x_d": x_d, "s": error, "s_eps": tuning_error(error, eps), "v": v, "u": u,
             "V": lyapunov(error, m_r)},
    laws={"controller": {"v": v}, "adaptation": {str(e): r for e, r in rates.items()}},
    command=v_in, dead_zone=dead_zone(v_in, b_r, b_l, m_r, m_l),
    switching={"s": error, "v": v},
    # What each derivation symbol is along the loop (the slope m is the true one, d = D(v) - m v).
    realization={s: error, x_d_rate: reference_rate, g: gain, m: m_r, d: u - m_r * v},
    dead_zone_parameters=(b_r, b_l, m_r, m_l),
)

CASE = Case(
    name="direct_law", title=DERIVATION.title, source=DERIVATION.source,
    derivations=(DERIVATION,), loop=LOOP,
    bounds=DeadZoneBounds(b_r=(0.1, 0.5), b_l=(-0.5, -0.1), m=(0.8, 1.2)),
    state_box={"x": (-1.0, 1.0)},
    properties=("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate"),
    dissipation=Dissipation(rates=(("k_d", "s_eps"),), claim="D1: V' <= -k_d s_eps^2"),
    horizons=Horizons(dt=1e-4, t_final=5.0, check=1.0),
)
