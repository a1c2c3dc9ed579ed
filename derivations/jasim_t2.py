"""Theorem 2 of paper 000 (Jasim), reconstructed: dead-zone bounds unknown.

``beta`` is any bound ``|Phi d(v)| <= beta`` (one exists: ``max(b_r, -b_l)``)::

    v = -k_d s - (Phi_hat |alpha| + sum_i Psi_hat_i |r_i|) sat(s/eps) - beta_hat sgn(s_eps)
    beta_hat' = gamma_beta |s_eps|  while beta_hat < beta_max, else 0
    V = (V of theorem 1) + (beta - beta_hat)^2/(2 gamma_beta)                    (derived)
    claim T2:  V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde,   beta_max >= beta

The observer and the Phi/Psi update laws are theorem 1's, imported from ``jasim_t1``.
"""

from __future__ import annotations

from pathlib import Path

import sympy as sp

from dzsym.derive.case import Benchmark
from dzsym.derive.class_a import DEAD_ZONE_SYMBOLS
from dzsym.derive.declare import Estimate, declare
from dzsym.derive.derivation import Assumption, Claim
from dzsym.model.conditions import check_plant_linear_part, check_projection_sets
from dzsym.model.filtered_error import sat

from . import jasim_t1 as t1

gamma_beta, beta_max = sp.symbols("gamma_beta beta_max", positive=True)
beta_min = sp.Symbol("beta_min", nonnegative=True)
beta_hat = sp.Symbol("betahat", real=True)
beta = sp.Symbol("beta", positive=True)
b_r, b_l, _, _ = DEAD_ZONE_SYMBOLS


def estimates(signals) -> dict:
    """Theorem 1's Phi/Psi updates and ``beta_hat'`` with projection; beta_hat starts at 0 (paper 000 section 4)."""
    rate = t1.projected(gamma_beta * sp.Abs(t1.s_eps_of(signals)), beta_hat, beta_max)
    return {**t1.estimates(signals), beta_hat: Estimate(rate, gain=gamma_beta, start=t1.START["beta"],
                                                        within=(beta_min, beta_max), of=beta)}


#: Theorem 1's design values without k*, and gamma_beta (ours).
DESIGN_VALUES = {**{k: v for k, v in t1.DESIGN_VALUES.items() if k != t1.k_star}, gamma_beta: 1.0}
#: beta_hat's projection set (paper 000 section 4: beta_hat starts at 0).
BETA_SET = {beta_min: 0.0, beta_max: 2.0}


def design_conditions() -> list:
    """The linear part, observer dissipation (A3) and the paper's projection sets, beta's included."""
    sets = t1.PAPER_SETS
    return [check_plant_linear_part(t1.EXAMPLE), t1.observer_condition(),
            *check_projection_sets(t1.EXAMPLE, phi=(sets[t1.Phi_min], sets[t1.Phi_max]),
                                   psi_upper=[sets[p] for p in t1.Psi_max], beta_upper=BETA_SET[beta_max])]


CASE = declare(
    "jasim_t2",
    title="Theorem 2 (Jasim): observer-based robust adaptive law, dead-zone bounds unknown",
    source="paper 000 eqs. (15)-(19), reconstructed (THEORY.md)",
    example=t1.EXAMPLE,
    command=lambda signals: (-t1.k_d * signals.s - t1.robust_term(signals) * sat(signals.s / t1.eps)
                             - beta_hat * sp.sign(t1.s_eps_of(signals))),
    estimates=estimates,
    observer=t1.observer,
    design_values=DESIGN_VALUES,
    set_values={**t1.PAPER_SETS, **BETA_SET},
    claim_values=t1.Q_VALUES,
    # The smallest admissible beta for the true dead zone: |Phi d(v)| = |d/m| <= max(b_r, -b_l).
    unknown_values={beta: sp.Max(b_r, -b_l)},
    hypotheses=lambda signals: t1.common_hypotheses(signals) + (
        Assumption("beta bound", sp.Abs(t1.Phi * signals.d) <= beta, "|Phi d(v)| <= beta (paper 000 eq. 14)"),
        Assumption("beta projection", beta_max >= beta, "beta_max >= beta"),
    ),
    claims=(Claim("T2", t1.T1.bound, "V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde (paper 000 theorem 2)"),),
    dissipation=t1.claimed_dissipation("T2"),
    property_values=t1.observer_rates,
    presets=t1.PRESETS,
    preset="consistent",
    projection_source="paper 000 eqs. 12-13",
    design_conditions=design_conditions,
    benchmark=Benchmark("theorem 2 on the LuGre link", Path(__file__).with_name("reference") / "jasim_t2_rk4.c",
                        speedup_target=100.0, adaptive_speedup_target=1000.0),
)
