"""A pendulum with a dead zone at its motor under a robust adaptive law in the style of Wang, Su and Hong.

    plant   q'' = -(g/l) sin(q) - (c/(M l^2)) q' + u/(M l^2),   u = D(v) = m v + d(v),   |d| <= rho
            (class A: q'' + a_1 Y_1 + a_2 Y_2 = b u, with Y_1 = sin(q), Y_2 = q')
    law     v = -k_d s + thetahat^T Y + phihat u_fd - k* sat(s/eps),   s = lambda q_tilde + q_tilde'
            thetahat_i' = -gamma Y_i s_eps,   phihat' = -eta u_fd s_eps
    claims  P1: V' <= -k_d s_eps^2 when k* >= rho/m_min; P1-no-gain: without that gain, refuted.

sin(q) is the value of the regressor Y_1 at the current point, a signal of the derivation like
every regressor value: the proof holds for every value it takes.
"""

import sympy as sp

import dzsym
from dzsym import Assumption, Claim, DeadZone, DeadZoneBounds, Estimate, PlantA, sat, tuning_error

t, q, q_rate = sp.symbols("t q qdot", real=True)
a1, a2 = sp.symbols("a_1 a_2", real=True)
b = sp.Symbol("b", positive=True)
PLANT = PlantA("pendulum", states=(q, q_rate), coefficients=(a1, a2), regressors=(sp.sin(q), q_rate), gain=b,
               time=t)
s, u_fd, Y, d = dzsym.signals_of(PLANT)
k_d, gamma, eta, eps, k_star, lam = sp.symbols("k_d gamma eta epsilon k_star lambda", positive=True)
thetahat = sp.symbols("thetahat_1 thetahat_2", real=True)
phihat = sp.Symbol("phihat", real=True)
m, m_min, m_max, rho = sp.symbols("m m_min m_max rho", positive=True)
s_eps = tuning_error(s, eps)

CASE = dzsym.declare(
    "pendulum", title="Robust adaptive law for a pendulum with a dead zone (after Wang, Su and Hong)",
    source="docs/examples/pendulum.py",
    # g/l = 9.81, c/(M l^2) = 0.5, 1/(M l^2) = 2: a 0.5 kg bob on a 1 m rod, lightly damped.
    plant=PLANT, true_values={a1: 9.81, a2: 0.5, b: 2.0}, reference=sp.sin(t) / 2, initial_state=(0.3, 0.0),
    dead_zone=DeadZone(b_r=0.5, b_l=-0.4, m_r=1.0),
    bounds=DeadZoneBounds(b_r=(0.2, 0.6), b_l=(-0.6, -0.2), m=(0.8, 1.2)),
    command=-k_d * s + sum(th * y for th, y in zip(thetahat, Y)) + phihat * u_fd - k_star * sat(s / eps),
    estimates={thetahat[0]: Estimate(-gamma * Y[0] * s_eps, gain=gamma, start=0.0),
               thetahat[1]: Estimate(-gamma * Y[1] * s_eps, gain=gamma, start=0.0),
               phihat: Estimate(-eta * u_fd * s_eps, gain=eta, start=0.5)},
    design_values={k_d: 5.0, gamma: 2.0, eta: 1.0, eps: 0.05, k_star: 1.0, lam: 2.0},
    hypotheses=(Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho"),
                Assumption("slope bounds", sp.And(m_min <= m, m <= m_max), "m in [m_min, m_max]"),
                Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min")),
    claims=(Claim("P1", -k_d * s_eps**2, "V' <= -k_d s_eps^2"),
            Claim("P1-no-gain", -k_d * s_eps**2, "without the robust gain", expect="refuted",
                  without=("robust gain",))),
)
