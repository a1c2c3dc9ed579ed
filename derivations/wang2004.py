"""Law W: Wang, Su and Hong (Automatica 2004), as restated in paper 001 eqs. (9)-(11).

    v = -k_d s + phi_hat u_fd + Y^T theta_hat - k* sat(s/eps)
    theta_hat' = -gamma Y s_eps,   phi_hat' = -eta u_fd s_eps,   k* >= rho/m_min
    V = s_eps^2/(2 b m) + |theta_hat - theta|^2/(2 gamma) + (phi_hat - phi)^2/(2 eta)   (derived)
    claim W1:  V' <= -k_d s_eps^2
"""

from __future__ import annotations

import sympy as sp

from dzsym.derive.case import Study
from dzsym.derive.declare import KNOWN_BOUNDS, SLOPE, Estimate, declare, signals_of
from dzsym.derive.derivation import Assumption, Claim
from dzsym.derive.variants import with_exact_dead_zone
from dzsym.model.examples import wang2004_example
from dzsym.model.filtered_error import sat, tuning_error

EXAMPLE = wang2004_example()
s, u_fd, Y, d = signals_of(EXAMPLE.plant)
k_d, gamma, eta, eps, k_star, lam = sp.symbols("k_d gamma eta epsilon k_star lambda", positive=True)
theta_hat = sp.symbols(f"thetahat_1:{len(Y) + 1}", real=True)
phi_hat = sp.Symbol("phihat", real=True)
m, (m_min, m_max, rho) = SLOPE, KNOWN_BOUNDS
s_eps = tuning_error(s, eps)
COMMAND = -k_d * s + phi_hat * u_fd + sum(y * th for y, th in zip(Y, theta_hat)) - k_star * sat(s / eps)
#: Paper 001 section V's design values, stated once: the loop's defaults and the design checks' inputs.
DESIGN_VALUES = {k_d: 10.0, gamma: 0.5, eta: 0.5, eps: 0.1, k_star: 2.5, lam: 10.0}
START = EXAMPLE.initial_estimates["case 1"]


def weakest_studies(derivation) -> tuple:
    """The smallest k* for W1 at the example's values: with |d| <= rho only, and with the exact dead zone."""
    bounds = EXAMPLE.bounds
    fixed = {m_min: bounds.m[0], m_max: bounds.m[1], rho: sp.nsimplify(float(bounds.rho)),
             k_d: sp.nsimplify(DESIGN_VALUES[k_d]), eps: sp.nsimplify(DESIGN_VALUES[eps])}
    bound_only = derivation.substitute(fixed, name="wang2004 (|d| <= rho)")
    exact = with_exact_dead_zone(derivation, command=COMMAND, slope=m, disturbance=d,
                                 b_r_bounds=bounds.b_r, b_l_bounds=bounds.b_l)
    exact = exact.substitute({m_min: bounds.m[0], m_max: bounds.m[1], k_d: fixed[k_d], eps: fixed[eps]},
                             name="wang2004 (exact dead zone)")
    paper = float(bounds.paper_gain_bound)
    return (Study("W1, k* with |d| <= rho only", bound_only, "W1", k_star, -2.0, 3.0, paper, without=("robust gain",)),
            Study("W1, k* with the exact dead zone", exact, "W1", k_star, -2.0, 3.0, paper, without=("robust gain",)))


CASE = declare(
    "wang2004",
    title="Law W (Wang, Su and Hong 2004): robust adaptive law with a boundary layer",
    source="paper 001 eqs. (9)-(11)",
    example=EXAMPLE,
    command=COMMAND,
    estimates={**{th: Estimate(-gamma * y * s_eps, gain=gamma, start=START) for th, y in zip(theta_hat, Y)},
               phi_hat: Estimate(-eta * u_fd * s_eps, gain=eta, start=START)},
    design_values=DESIGN_VALUES,
    hypotheses=(
        Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho (paper 001 eq. 5)"),
        Assumption("slope bounds", sp.And(m_min <= m, m <= m_max), "m in [m_min, m_max] (A4)"),
        Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min (after eq. 11)"),
    ),
    claims=(Claim("W1", -k_d * s_eps**2, "V' <= -k_d s_eps^2 along law W (Wang et al. 2004, paper 001 sec. III)"),),
    # The claims hold for every eps > 0, and eps is where a mistyped tuning error hides: the paper's 0.1
    # and ten times thinner (a k* = 0 slip shows at 0.01, not at 0.1).
    design_ranges={"epsilon": (0.01, 0.1)},
    studies=weakest_studies,
)
