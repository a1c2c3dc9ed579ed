"""A first-order plant with a dead zone, a robust adaptive law and its Lyapunov claim (docs/TOUR.md).

    plant   s' = a y + b u,   u = m v + d(v),   |d| <= rho,   m >= m_min   (y: the regressor's value)
    law     v = -k_d s - thetahat y - k* sgn(s),   thetahat' = gamma y s
    V       s^2/(2 b m) + (thetahat - a/(b m))^2/(2 gamma)
    claims  MY1: V' <= -k_d s^2 when k* >= rho/m_min; MY1-no-gain: without that gain it is refuted.
"""

import sympy as sp

from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation

s, y, d, a, thetahat = sp.symbols("s y d a thetahat", real=True)
b, m, m_min, rho, k_d, k_star, gamma = sp.symbols("b m m_min rho k_d k_star gamma", positive=True)
v = -k_d * s - thetahat * y - k_star * sp.sign(s)


def derivation() -> Derivation:
    return Derivation(
        name="my_law", title="Robust adaptive law for a first-order plant with a dead zone", source="docs/TOUR.md",
        dynamics={s: a * y + b * (m * v + d), thetahat: gamma * y * s},
        lyapunov=s**2 / (2 * b * m) + (thetahat - a / (b * m)) ** 2 / (2 * gamma),
        signals=(y, d), unknowns=(a, b, m), design=(k_d, k_star, gamma, m_min, rho),
        hypotheses=(Assumption("disturbance bound", sp.Abs(d) <= rho),
                    Assumption("slope bound", m >= m_min),
                    Assumption("robust gain", k_star >= rho / m_min)),
        claims=(Claim("MY1", -k_d * s**2, "V' <= -k_d s^2"),
                Claim("MY1-no-gain", -k_d * s**2, expect=REFUTED, without=("robust gain",))),
    )
