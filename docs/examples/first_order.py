"""A first-order plant with a dead zone and a robust adaptive law, through every stage of dzsym (docs/TOUR.md).

    plant   x' = a sin(x) + b u,   u = D(v) = m v + d(v),   |d| <= rho,   m in [m_min, m_max]
    law     v = -k_d s + phihat u_fd + thetahat Y - k* sat(s/eps),   s = x - x_d,   u_fd = x_d'
            thetahat' = -gamma Y s_eps,   phihat' = -eta u_fd s_eps,   Y = -sin(x)
    claims  F1: V' <= -k_d s_eps^2 when k* >= rho/m_min; F1-no-gain: without that gain, refuted.

The law is written once, in the signal symbols of its plant's class (A: ``x' + a Y = b u``);
``dzsym.declare`` derives the rest: V (the standard adaptive candidate from the estimates and their
gains), the derivation, the closed loop, the properties, the state box and the horizons.
``dzsym list first_order.py`` shows what was derived.
"""

import sympy as sp

import dzsym
from dzsym import Assumption, Claim, DeadZone, DeadZoneBounds, Estimate, PlantA, sat, tuning_error

t, x, a = sp.symbols("t x a", real=True)
b = sp.Symbol("b", positive=True)
PLANT = PlantA("first_order", states=(x,), coefficients=(a,), regressors=(-sp.sin(x),), gain=b, time=t)
s, u_fd, (Y,), d = dzsym.signals_of(PLANT)
k_d, gamma, eta, eps, k_star, lam = sp.symbols("k_d gamma eta epsilon k_star lambda", positive=True)
thetahat, phihat = sp.symbols("thetahat phihat", real=True)
m, m_min, m_max, rho = sp.symbols("m m_min m_max rho", positive=True)  # the unknown slope, the known bounds
s_eps = tuning_error(s, eps)

CASE = dzsym.declare(
    "first_order", title="Robust adaptive law for a first-order plant with a dead zone", source="docs/TOUR.md",
    plant=PLANT, true_values={a: 1.5, b: 2.0}, reference=sp.sin(t), initial_state=(0.5,),
    dead_zone=DeadZone(b_r=0.4, b_l=-0.3, m_r=1.1),
    bounds=DeadZoneBounds(b_r=(0.1, 0.5), b_l=(-0.5, -0.1), m=(0.8, 1.2)),
    parameter_ranges={a: (1.0, 2.0), b: (1.5, 2.5)},  # what a target may assume of the true a, b
    command=-k_d * s + phihat * u_fd + thetahat * Y - k_star * sat(s / eps),
    estimates={thetahat: Estimate(-gamma * Y * s_eps, gain=gamma, start=0.0),
               phihat: Estimate(-eta * u_fd * s_eps, gain=eta, start=0.5)},
    design_values={k_d: 4.0, gamma: 1.0, eta: 1.0, eps: 0.05, k_star: 1.0, lam: 1.0},
    hypotheses=(Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho"),
                Assumption("slope bounds", sp.And(m_min <= m, m <= m_max), "m in [m_min, m_max]"),
                Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min")),
    claims=(Claim("F1", -k_d * s_eps**2, "V' <= -k_d s_eps^2"),
            Claim("F1-no-gain", -k_d * s_eps**2, "without the robust gain", expect="refuted", without=("robust gain",))),
)
