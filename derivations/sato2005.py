"""Law S: Sato and Tsuruta's adaptive H-infinity law (paper 001 eqs. 12-19).

    v = -k_d s + phi_hat u_fd + Y^T theta_hat + v_h,   v_h = -s/(2 delta)
    theta_hat' = -gamma Y s,   phi_hat' = -eta u_fd s
    V = s^2/(2 b m) + |theta_hat - theta|^2/(2 gamma) + (phi_hat - phi)^2/(2 eta)   (derived, eq. 19)
    HJI (eq. 13):  -k_d + (1/gamma_inf^2 - 1/delta)/4 + h <= 0
    claim S1:  V' <= -h s^2 - delta v_h^2 + gamma_inf^2 (d/m)^2     (pointwise, any d)

Paper 001 eq. (21) prints ``1/gamma_inf`` where the derivation needs ``1/gamma_inf^2``; claim
S1-eq21 states its first line as printed and is expected to be refuted.
"""

from __future__ import annotations

from pathlib import Path

import sympy as sp

from dzsym.derive.case import Benchmark
from dzsym.derive.declare import SLOPE as m
from dzsym.derive.declare import Estimate, declare, signals_of
from dzsym.derive.derivation import REFUTED, Assumption, Claim
from dzsym.model.conditions import check_hji, check_plant_linear_part
from dzsym.model.examples import wang2004_example

EXAMPLE = wang2004_example()
s, u_fd, Y, d = signals_of(EXAMPLE.plant)
k_d, gamma, eta, delta, lam = sp.symbols("k_d gamma eta delta lambda", positive=True)
gamma_inf, h = sp.symbols("gamma_inf h", positive=True)
theta_hat = sp.symbols(f"thetahat_1:{len(Y) + 1}", real=True)
phi_hat = sp.Symbol("phihat", real=True)
v_h = -s / (2 * delta)
START = EXAMPLE.initial_estimates["case 1"]

#: Paper 001 section V's values for law S, stated once. gamma_inf and h are not stated by the paper:
#: ours, chosen to satisfy its HJI condition (13) with k_d = 10 and delta = 0.01.
DESIGN_VALUES = {k_d: 10.0, gamma: 0.5, eta: 0.5, delta: 0.01, lam: 10.0}
CLAIM_VALUES = {gamma_inf: 0.1, h: 1.0}
HJI = Assumption("HJI", -k_d + (1 / gamma_inf**2 - 1 / delta) / 4 + h <= 0, "HJI condition, paper 001 eq. (13)")
#: The property checks read S1 at the largest h the HJI condition allows at each run's k_d and delta
#: (the tightest claim the proof covers: h = 1 leaves k_d - 1 of slack, enough to hide a halved
#: gain), never below the stated h (where the HJI fails at the stated h, the design check says so).
H_LARGEST = sp.Max(CLAIM_VALUES[h], sp.solve(sp.Eq(HJI.relation.lhs - HJI.relation.rhs, 0), h)[0])


def _eq21_first_line(gain_term) -> sp.Expr:
    return -sp.Rational(1, 4) * (gain_term - 1 / delta) * s**2 - h * s**2 + v_h * s + d / m * s


def design_conditions() -> list:
    """The HJI condition (13) at the design values, and the plant's linear part."""
    values = {**DESIGN_VALUES, **CLAIM_VALUES}
    return [check_hji(values[k_d], values[gamma_inf], values[delta], values[h]), check_plant_linear_part(EXAMPLE)]


CASE = declare(
    "sato2005",
    title="Law S (Sato and Tsuruta 2005): adaptive H-infinity law without saturation",
    source="paper 001 eqs. (14)-(17)",
    example=EXAMPLE,
    command=-k_d * s + phi_hat * u_fd + sum(y * th for y, th in zip(Y, theta_hat)) + v_h,
    estimates={**{th: Estimate(-gamma * y * s, gain=gamma, start=START) for th, y in zip(theta_hat, Y)},
               phi_hat: Estimate(-eta * u_fd * s, gain=eta, start=START)},
    design_values=DESIGN_VALUES,
    claim_values=CLAIM_VALUES,
    outputs={"v_h": v_h},
    hypotheses=(HJI,),
    claims=(
        Claim("S1", -h * s**2 - delta * v_h**2 + gamma_inf**2 * (d / m) ** 2,
              "V' <= -h s^2 - delta v_h^2 + gamma_inf^2 (d/m)^2 (paper 001 theorem 1, eq. 21)"),
        Claim("S1-eq21", _eq21_first_line(1 / gamma_inf),
              "V' <= -(1/gamma_inf - 1/delta) s^2/4 - h s^2 + v_h s + (d/m) s: eq. (21) as printed", expect=REFUTED),
        Claim("S1-eq21-corrected", _eq21_first_line(1 / gamma_inf**2),
              "eq. (21)'s first line with 1/gamma_inf^2, as eq. (13) needs"),
    ),
    property_values={str(gamma_inf): CLAIM_VALUES[gamma_inf], str(h): H_LARGEST},
    design_conditions=design_conditions,
    benchmark=Benchmark("law S on paper 001's plant", Path(__file__).with_name("reference") / "sato2005_rk4.c",
                        speedup_target=10.0, adaptive_speedup_target=100.0),
)
