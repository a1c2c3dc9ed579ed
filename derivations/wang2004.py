"""Law W: Wang, Su and Hong (Automatica 2004), as restated in paper 001 eqs. (9)-(11).

    v = -k_d s + phi_hat u_fd + Y^T theta_hat - k* sat(s/eps)
    theta_hat' = -gamma Y s_eps,   phi_hat' = -eta u_fd s_eps,   k* >= rho/m_min
    V = s_eps^2/(2 b m) + |theta_hat - theta|^2/(2 gamma) + (phi_hat - phi)^2/(2 eta)
    claim W1:  V' <= -k_d s_eps^2
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from dzsym.derive.case import Case, Dissipation, Study
from dzsym.derive.class_a import (
    adaptive_lyapunov,
    class_a_closed_loop,
    class_a_dynamics,
    class_a_signals,
    initial_estimate_presets,
)
from dzsym.derive.closed_loop import AdaptiveLaw
from dzsym.derive.derivation import Assumption, Claim, Derivation
from dzsym.derive.variants import with_exact_dead_zone
from dzsym.model.conditions import check_plant_linear_part, check_robust_gain
from dzsym.model.examples import wang2004_example
from dzsym.model.filtered_error import sat, tuning_error

EXAMPLE = wang2004_example()
PLANT = EXAMPLE.plant
SIGNALS = class_a_signals(len(PLANT.coefficients))
s, u_fd, Y, d = SIGNALS.s, SIGNALS.u_fd, SIGNALS.Y, SIGNALS.d

k_d, gamma, eta, eps, k_star, lam = sp.symbols("k_d gamma eta epsilon k_star lambda", positive=True)
theta_hat = sp.symbols(f"thetahat_1:{len(Y) + 1}", real=True)
phi_hat = sp.Symbol("phihat", real=True)
s_eps = tuning_error(s, eps)

LAW = AdaptiveLaw(
    name="wang2004",
    title="Law W (Wang, Su and Hong 2004): robust adaptive law with a boundary layer",
    source="paper 001 eqs. (9)-(11)",
    plant_class="A",
    command=-k_d * s + phi_hat * u_fd + sum(y * th for y, th in zip(Y, theta_hat)) - k_star * sat(s / eps),
    estimates={**{th: -gamma * y * s_eps for th, y in zip(theta_hat, Y)}, phi_hat: -eta * u_fd * s_eps},
    design=(k_d, gamma, eta, eps, k_star, lam),
)

#: The unknown common slope and the known bounds of paper 001 (A4) and eq. (6).
m = sp.Symbol("m", positive=True)
m_min, m_max, rho = sp.symbols("m_min m_max rho", positive=True)


def lyapunov(slope) -> sp.Expr:
    """``V`` of paper 001 for law W."""
    return adaptive_lyapunov(PLANT, s_eps, theta_hat, phi_hat, gamma, eta, slope)


HYPOTHESES = (
    Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho (paper 001 eq. 5)"),
    Assumption("slope bounds", sp.And(m_min <= m, m <= m_max), "m in [m_min, m_max] (A4)"),
    Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min (after eq. 11)"),
)


def derivation(the_law: AdaptiveLaw = LAW) -> Derivation:
    """The pointwise derivation of claim W1."""
    return Derivation(
        name="wang2004",
        title=the_law.title,
        source=the_law.source,
        dynamics=class_a_dynamics(the_law, PLANT, SIGNALS, m),
        lyapunov=lyapunov(m),
        signals=SIGNALS.all,
        unknowns=(*PLANT.coefficients, PLANT.gain, m),
        design=(k_d, gamma, eta, eps, k_star, m_min, m_max, rho),
        hypotheses=HYPOTHESES,
        claims=(
            Claim("W1", -k_d * s_eps**2, "V' <= -k_d s_eps^2 along law W (Wang et al. 2004, paper 001 sec. III)"),
        ),
    )


def derivations() -> list:
    return [derivation()]


#: Paper 001 section V's design values, stated once: the loop's defaults and the design checks' inputs.
DESIGN_VALUES = {k_d: 10.0, gamma: 0.5, eta: 0.5, eps: 0.1, k_star: 2.5, lam: 10.0}


def closed_loop(the_law: AdaptiveLaw = LAW):
    """Law W on paper 001's plant (eq. 22) with section V's values and case 1's initial estimates."""
    start = EXAMPLE.initial_estimates["case 1"]
    return class_a_closed_loop(
        the_law, EXAMPLE, SIGNALS, lam=lam, eps=eps, lyapunov_terms=lyapunov, slope=m,
        design_values=DESIGN_VALUES, initial_estimates={e: start for e in the_law.estimates},
    )


def rebuild(the_law: AdaptiveLaw) -> Case:
    """The case with its derivation and loop built from ``the_law`` (a mutant of law W)."""
    return replace(CASE, derivations=(derivation(the_law),), loop=closed_loop(the_law), law=the_law, studies=())


def weakest_studies() -> list:
    """The smallest k* for W1 at the example's values: with |d| <= rho only, and with the exact dead zone."""
    bounds = EXAMPLE.bounds
    fixed = {m_min: bounds.m[0], m_max: bounds.m[1], rho: sp.nsimplify(float(bounds.rho)),
             k_d: sp.nsimplify(DESIGN_VALUES[k_d]), eps: sp.nsimplify(DESIGN_VALUES[eps])}
    paper = float(bounds.paper_gain_bound)
    bound_only = derivation().substitute(fixed, name="wang2004 (|d| <= rho)")
    exact = with_exact_dead_zone(derivation(), command=LAW.command, slope=m, disturbance=d,
                                 b_r_bounds=bounds.b_r, b_l_bounds=bounds.b_l)
    exact = exact.substitute({m_min: bounds.m[0], m_max: bounds.m[1], k_d: fixed[k_d], eps: fixed[eps]},
                             name="wang2004 (exact dead zone)")
    return [
        Study("W1, k* with |d| <= rho only", bound_only, "W1", k_star, -2.0, 3.0, paper, without=("robust gain",)),
        Study("W1, k* with the exact dead zone", exact, "W1", k_star, -2.0, 3.0, paper, without=("robust gain",)),
    ]


def design_conditions() -> list:
    """The paper's robust-gain condition at the design k*, and the plant's linear part."""
    return [check_robust_gain(DESIGN_VALUES[k_star], EXAMPLE.bounds), check_plant_linear_part(EXAMPLE)]


CASE = Case(
    name="wang2004",
    title=LAW.title,
    source=LAW.source,
    derivations=derivations(),
    loop=closed_loop(),
    bounds=EXAMPLE.bounds,
    state_box=EXAMPLE.state_box,
    properties=("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate"),
    # The claims hold for every eps > 0, and eps is where a mistyped tuning error hides: the paper's 0.1
    # and ten times thinner (a k* = 0 slip shows at 0.01, not at 0.1).
    design_ranges={"epsilon": (0.01, 0.1)},
    dissipation=Dissipation(rates=(("k_d", "s_eps"),), claim="W1: V' <= -k_d s_eps^2"),
    horizons=EXAMPLE.horizons,
    presets=initial_estimate_presets(LAW, EXAMPLE),
    studies=tuple(weakest_studies()),
    design_conditions=design_conditions,
    hypothesis_values=EXAMPLE.bounds.named_values(),
    law=LAW,
    rebuild=rebuild,
)
