"""Law S: Sato and Tsuruta's adaptive H-infinity law (paper 001 eqs. 12-19).

    v = -k_d s + phi_hat u_fd + Y^T theta_hat + v_h,   v_h = -s/(2 delta)
    theta_hat' = -gamma Y s,   phi_hat' = -eta u_fd s
    V = s^2/(2 b m) + |theta_hat - theta|^2/(2 gamma) + (phi_hat - phi)^2/(2 eta)
    HJI (eq. 13):  -k_d + (1/gamma_inf^2 - 1/delta)/4 + h <= 0
    claim S1:  V' <= -h s^2 - delta v_h^2 + gamma_inf^2 (d/m)^2     (pointwise, any d)

Paper 001 eq. (21) prints ``1/gamma_inf`` where the derivation needs ``1/gamma_inf^2``; claim
S1-eq21 states its first line as printed and is expected to be refuted.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import sympy as sp

from dzsym.derive.case import Benchmark, Case, Dissipation
from dzsym.derive.class_a import (
    adaptive_lyapunov,
    class_a_closed_loop,
    class_a_dynamics,
    class_a_signals,
    initial_estimate_presets,
)
from dzsym.derive.closed_loop import AdaptiveLaw
from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation
from dzsym.model.conditions import check_hji, check_plant_linear_part
from dzsym.model.examples import wang2004_example

EXAMPLE = wang2004_example()
PLANT = EXAMPLE.plant
SIGNALS = class_a_signals(len(PLANT.coefficients))
s, u_fd, Y, d = SIGNALS.s, SIGNALS.u_fd, SIGNALS.Y, SIGNALS.d

k_d, gamma, eta, delta, lam = sp.symbols("k_d gamma eta delta lambda", positive=True)
gamma_inf, h = sp.symbols("gamma_inf h", positive=True)
theta_hat = sp.symbols(f"thetahat_1:{len(Y) + 1}", real=True)
phi_hat = sp.Symbol("phihat", real=True)
v_h = -s / (2 * delta)

LAW = AdaptiveLaw(
    name="sato2005",
    title="Law S (Sato and Tsuruta 2005): adaptive H-infinity law without saturation",
    source="paper 001 eqs. (14)-(17)",
    plant_class="A",
    command=-k_d * s + phi_hat * u_fd + sum(y * th for y, th in zip(Y, theta_hat)) + v_h,
    estimates={**{th: -gamma * y * s for th, y in zip(theta_hat, Y)}, phi_hat: -eta * u_fd * s},
    design=(k_d, gamma, eta, delta, lam),
)

m = sp.Symbol("m", positive=True)


def lyapunov(slope) -> sp.Expr:
    """Paper 001 eq. (19)."""
    return adaptive_lyapunov(PLANT, s, theta_hat, phi_hat, gamma, eta, slope)


HJI = Assumption(
    "HJI", -k_d + (1 / gamma_inf**2 - 1 / delta) / 4 + h <= 0, "HJI condition, paper 001 eq. (13)"
)


def _eq21_first_line(gain_term) -> sp.Expr:
    return -sp.Rational(1, 4) * (gain_term - 1 / delta) * s**2 - h * s**2 + v_h * s + d / m * s


def derivation(the_law: AdaptiveLaw = LAW) -> Derivation:
    """The pointwise derivation of S1 and of eq. (21) as printed and as corrected."""
    return Derivation(
        name="sato2005",
        title=the_law.title,
        source=the_law.source,
        dynamics=class_a_dynamics(the_law, PLANT, SIGNALS, m),
        lyapunov=lyapunov(m),
        signals=SIGNALS.all,
        unknowns=(*PLANT.coefficients, PLANT.gain, m),
        design=(k_d, gamma, eta, delta, gamma_inf, h),
        hypotheses=(HJI,),
        claims=(
            Claim("S1", -h * s**2 - delta * v_h**2 + gamma_inf**2 * (d / m) ** 2,
                  "V' <= -h s^2 - delta v_h^2 + gamma_inf^2 (d/m)^2 (paper 001 theorem 1, eq. 21)"),
            Claim("S1-eq21", _eq21_first_line(1 / gamma_inf),
                  "V' <= -(1/gamma_inf - 1/delta) s^2/4 - h s^2 + v_h s + (d/m) s: eq. (21) as printed",
                  expect=REFUTED),
            Claim("S1-eq21-corrected", _eq21_first_line(1 / gamma_inf**2),
                  "eq. (21)'s first line with 1/gamma_inf^2, as eq. (13) needs"),
        ),
    )


def derivations() -> list:
    return [derivation()]


#: Paper 001 section V's values for law S, stated once. gamma_inf and h are not stated by the paper:
#: ours, chosen to satisfy its HJI condition (13) with k_d = 10 and delta = 0.01.
DESIGN_VALUES = {k_d: 10.0, gamma: 0.5, eta: 0.5, delta: 0.01, lam: 10.0}
CLAIM_VALUES = {gamma_inf: 0.1, h: 1.0}
#: The property checks read S1 at the largest h the HJI condition allows at each run's k_d and delta
#: (the tightest claim the proof covers: h = 1 leaves k_d - 1 of slack, enough to hide a halved
#: gain), never below the stated h (where the HJI fails at the stated h, the design check says so).
H_LARGEST = sp.Max(CLAIM_VALUES[h], sp.solve(sp.Eq(HJI.relation.lhs - HJI.relation.rhs, 0), h)[0])


def closed_loop(the_law: AdaptiveLaw = LAW):
    """Law S on paper 001's plant (eq. 22) with section V's values and case 1's initial estimates."""
    start = EXAMPLE.initial_estimates["case 1"]
    return class_a_closed_loop(
        the_law, EXAMPLE, SIGNALS, lam=lam, eps=None, lyapunov_terms=lyapunov, slope=m,
        design_values=DESIGN_VALUES, initial_estimates={e: start for e in the_law.estimates},
        extra_outputs={"v_h": v_h},
    )


def rebuild(the_law: AdaptiveLaw) -> Case:
    """The case with its derivation and loop built from ``the_law`` (a mutant of law S)."""
    return replace(CASE, derivations=(derivation(the_law),), loop=closed_loop(the_law), law=the_law)


def design_conditions() -> list:
    """The HJI condition (13) at the design values, and the plant's linear part."""
    values = {**DESIGN_VALUES, **CLAIM_VALUES}
    return [check_hji(values[k_d], values[gamma_inf], values[delta], values[h]), check_plant_linear_part(EXAMPLE)]


CASE = Case(
    name="sato2005",
    title=LAW.title,
    source=LAW.source,
    derivations=derivations(),
    loop=closed_loop(),
    bounds=EXAMPLE.bounds,
    state_box=EXAMPLE.state_box,
    properties=("bounded", "in_sets", "dissipation", "energy", "rate"),
    dissipation=Dissipation(rates=(("h", "s"), ("delta", "v_h")), supply=("gamma_inf", "d_over_m"),
                            claim="S1: V' <= -h s^2 - delta v_h^2 + gamma_inf^2 (d/m)^2"),
    property_values={str(gamma_inf): CLAIM_VALUES[gamma_inf], str(h): H_LARGEST},
    horizons=EXAMPLE.horizons,
    presets=initial_estimate_presets(LAW, EXAMPLE),
    design_conditions=design_conditions,
    hypothesis_values={str(k): v for k, v in CLAIM_VALUES.items()},
    law=LAW,
    rebuild=rebuild,
    benchmark=Benchmark("law S on paper 001's plant", Path(__file__).with_name("reference") / "sato2005_rk4.c", speedup_target=10.0,
                        adaptive_speedup_target=100.0),
)
