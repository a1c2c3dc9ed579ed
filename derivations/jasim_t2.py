"""Theorem 2 of paper 000 (Jasim), reconstructed: dead-zone bounds unknown.

``beta`` is any bound ``|Phi d(v)| <= beta`` (one exists: ``max(b_r, -b_l)``)::

    v = -k_d s - (Phi_hat |alpha| + sum_i Psi_hat_i |r_i|) sat(s/eps) - beta_hat sgn(s_eps)
    beta_hat' = gamma_beta |s_eps|  while beta_hat < beta_max, else 0
    V = (V of theorem 1) + (beta - beta_hat)^2/(2 gamma_beta)
    claim T2:  V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde,   beta_max >= beta

The observer and the Phi/Psi update laws are theorem 1's, imported from ``jasim_t1``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import sympy as sp

from dzsym.derive.case import Benchmark, Case
from dzsym.derive.class_a import DEAD_ZONE_SYMBOLS
from dzsym.derive.class_b import class_b_signals
from dzsym.derive.closed_loop import AdaptiveLaw
from dzsym.derive.derivation import Assumption, Claim, Derivation
from dzsym.model.conditions import check_plant_linear_part, check_projection_sets
from dzsym.model.filtered_error import sat, tuning_error

from . import jasim_t1 as t1

gamma_beta, beta_max = sp.symbols("gamma_beta beta_max", positive=True)
beta_min = sp.Symbol("beta_min", nonnegative=True)
beta_hat = sp.Symbol("betahat", real=True)
beta = sp.Symbol("beta", positive=True)


def law(signals=t1.SIGNALS, *, correction=True) -> AdaptiveLaw:
    s_eps = tuning_error(signals.s, t1.eps)
    command = (-t1.k_d * signals.s - t1.robust_term(signals) * sat(signals.s / t1.eps)
               - beta_hat * sp.sign(s_eps))
    estimates = t1.parameter_updates(signals, s_eps)
    estimates[beta_hat] = t1.projected(gamma_beta * sp.Abs(s_eps), beta_hat, beta_max)
    base = t1.law(signals, correction=correction)
    return AdaptiveLaw(
        name="jasim_t2",
        title="Theorem 2 (Jasim): observer-based robust adaptive law, dead-zone bounds unknown",
        source="paper 000 eqs. (15)-(19), reconstructed (THEORY.md)",
        plant_class="B",
        command=command,
        estimates=estimates,
        observer=t1.observer(signals, s_eps, correction=correction),
        estimate_sets={**base.estimate_sets, beta_hat: (beta_min, beta_max)},
        design=(t1.k_d, t1.eta, t1.eps, t1.lam, *t1.Gamma, *t1.P_z, gamma_beta),
    )


LAW = law()


def derivation(*, correction=True, name="jasim_t2", the_law: AdaptiveLaw | None = None) -> Derivation:
    signals = class_b_signals(t1.P_COUNT, t1.Q_COUNT, t1.COUPLING)
    the_law = law(signals, correction=correction) if the_law is None else the_law
    s_eps = tuning_error(signals.s, t1.eps)
    return Derivation(
        name=name,
        title=the_law.title,
        source=the_law.source,
        dynamics=t1.pointwise(signals, the_law),
        lyapunov=t1.lyapunov(s_eps, t1.Phi, t1.Psi, t1.Z_tilde) + (beta - beta_hat) ** 2 / (2 * gamma_beta),
        signals=signals.all,
        unknowns=(t1.Phi, *t1.Psi, signals.d, beta),
        design=(t1.k_d, t1.eta, t1.eps, t1.w, *t1.Gamma, *t1.P_z, *t1.Q_z, t1.Phi_max, *t1.Psi_max,
                t1.m_min, t1.m_max, gamma_beta, beta_max),
        hypotheses=t1.common_hypotheses(signals) + (
            Assumption("beta bound", sp.Abs(t1.Phi * signals.d) <= beta, "|Phi d(v)| <= beta (paper 000 eq. 14)"),
            Assumption("beta projection", beta_max >= beta, "beta_max >= beta"),
        ),
        claims=(Claim("T2", t1.claim_bound(s_eps),
                      "V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde (paper 000 theorem 2)"),),
    )


def derivations() -> list:
    return [derivation()]


#: Theorem 1's design values without k*, and gamma_beta (ours).
DESIGN_VALUES = {**{k: v for k, v in t1.DESIGN_VALUES.items() if k != t1.k_star}, gamma_beta: 1.0}
#: beta_hat's projection set (paper 000 section 4: beta_hat starts at 0).
BETA_SET = {beta_min: 0.0, beta_max: 2.0}


def closed_loop(the_law: AdaptiveLaw = LAW):
    """Theorem 2's law on the LuGre link with the paper's sets; ``beta_hat`` starts at 0 (paper 000 section 4)."""
    b_r, b_l, _, _ = DEAD_ZONE_SYMBOLS
    # The smallest admissible beta for the true dead zone: |Phi d(v)| = |d/m| <= max(b_r, -b_l).
    true_beta = sp.Max(b_r, -b_l)
    loop = t1.closed_loop(the_law=the_law, design_values=DESIGN_VALUES, extra_sets=BETA_SET,
                          extra_lyapunov=(true_beta - beta_hat) ** 2 / (2 * gamma_beta))
    return replace(loop, realization={**loop.realization, beta: true_beta})


def design_conditions() -> list:
    """The linear part, observer dissipation (A3) and the paper's projection sets, beta's included."""
    sets = t1.PAPER_SETS
    return [check_plant_linear_part(t1.EXAMPLE), t1.observer_condition(),
            *check_projection_sets(t1.EXAMPLE, phi=(sets[t1.Phi_min], sets[t1.Phi_max]),
                                   psi_upper=[sets[p] for p in t1.Psi_max], beta_upper=BETA_SET[beta_max])]


def rebuild(the_law: AdaptiveLaw) -> Case:
    """The case with its derivation and loop built from ``the_law`` (a mutant of theorem 2's law)."""
    return replace(CASE, derivations=(derivation(the_law=the_law),), loop=closed_loop(the_law), law=the_law)


LOOP = closed_loop()
DISSIPATION, OBSERVER_RATES = t1.claimed_dissipation("T2", LOOP)

CASE = Case(
    name="jasim_t2",
    title=LAW.title,
    source=LAW.source,
    projection_source="paper 000 eqs. 12-13",
    derivations=derivations(),
    loop=LOOP,
    bounds=t1.EXAMPLE.bounds,
    state_box=t1.EXAMPLE.state_box,
    tied_states=t1.EXAMPLE.tied_states,
    properties=("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate"),
    dissipation=DISSIPATION,
    property_values=OBSERVER_RATES,
    horizons=t1.EXAMPLE.horizons,
    presets=t1.PRESETS,
    preset="consistent",
    design_conditions=design_conditions,
    hypothesis_values=t1.EXAMPLE.bounds.named_values(),
    law=LAW,
    rebuild=rebuild,
    benchmark=Benchmark("theorem 2 on the LuGre link", Path(__file__).with_name("reference") / "jasim_t2_rk4.c", speedup_target=100.0,
                        adaptive_speedup_target=1000.0),
)
