"""Theorem 1 of paper 000 (Jasim), reconstructed: dead-zone bounds known.

    v = -k_d s - (Phi_hat |alpha| + sum_i Psi_hat_i |r_i| + k*) sat(s/eps),   k* >= rho/m_min
    Z_hat' = B(x) Z_hat + a(x) + P_z^-1 G(x) sgn(Psi) s_eps                      (observer)
    Phi_hat' = eta |alpha| |s_eps|       while Phi_hat < Phi_max, else 0        (projection)
    Psi_hat_i' = Gamma_i |r_i| |s_eps|   while Psi_hat_i < Psi_max_i, else 0
    V = s_eps^2/(2 w m) + (Phi - Phi_hat)^2/(2 eta) + sum_i (|Psi_i| - Psi_hat_i)^2/(2 Gamma_i)
        + 1/2 Z_tilde^T D P_z Z_tilde,   D = diag(|Psi_k(j)|)                    (derived)
    claim T1:  V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde

The observer and the Phi/Psi update laws are shared with theorem 2 (``jasim_t2``), which
imports them from here. The findings T1-dense-G and T1-full-B read the same law at signals without
the structure the proof needs (one nonzero per row of G; B diagonal) and are expected to be refuted.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from dzsym.derive.assumptions import matrix_inequality
from dzsym.derive.case import Dissipation, Preset
from dzsym.derive.class_b import class_b_signals
from dzsym.derive.declare import KNOWN_BOUNDS, Estimate, Variant, class_b_unknowns, declare, signals_of
from dzsym.derive.derivation import REFUTED, Assumption, Claim
from dzsym.model.conditions import (
    check_observer_dissipation,
    check_plant_linear_part,
    check_projection_sets,
    check_robust_gain,
)
from dzsym.model.examples import lugre_link_example
from dzsym.model.filtered_error import sat, tuning_error

EXAMPLE = lugre_link_example()
PLANT, START = EXAMPLE.plant, EXAMPLE.initial_estimates
P_COUNT, Q_COUNT = len(PLANT.unmeasured), len(PLANT.parameters)
COUPLING = PLANT.coupling_columns()
#: sgn(Psi) = sgn(Theta) (Phi > 0), known by assumption A4.
PSI_SIGNS = PLANT.parameter_signs
SIGNALS = signals_of(PLANT)
Phi, Psi, w, Z_tilde = class_b_unknowns(PLANT)

k_d, eta, eps, k_star, lam = sp.symbols("k_d eta epsilon k_star lambda", positive=True)
Gamma = sp.symbols(f"Gamma_1:{Q_COUNT + 1}", positive=True)
P_z = sp.symbols(f"P_1:{P_COUNT + 1}", positive=True)
Q_z = sp.symbols(f"Q_1:{P_COUNT + 1}", nonnegative=True)
Phi_max, Phi_min = sp.symbols("Phi_max Phi_min", positive=True)
Psi_max = sp.symbols(f"Psimax_1:{Q_COUNT + 1}", positive=True)
Psi_min = sp.symbols(f"Psimin_1:{Q_COUNT + 1}", positive=True)
m_min, m_max, rho = KNOWN_BOUNDS
Phi_hat = sp.Symbol("Phihat", real=True)
Psi_hat = sp.symbols(f"Psihat_1:{Q_COUNT + 1}", real=True)


def s_eps_of(signals):
    return tuning_error(signals.s, eps)


def observer(signals, *, correction=True) -> dict:
    """``Z_hat' = B Z_hat + a + P_z^-1 G sgn(Psi) s_eps`` (paper 000 eq. 11); P_j weighs Ztilde_j in V."""
    G, B = signals.G, signals.B
    rates = {}
    for j, z_hat in enumerate(signals.Z_hat):
        rate = sum(B[j, k] * signals.Z_hat[k] for k in range(P_COUNT)) + signals.a[j]
        if correction:
            rate += sum(G[j, k] * PSI_SIGNS[k] for k in range(Q_COUNT)) * s_eps_of(signals) / P_z[j]
        rates[z_hat] = Estimate(rate, gain=P_z[j], start=START["Z_hat"][j])
    return rates


def projected(rate, estimate, upper):
    """The projection of paper 000 eqs. (12)-(13): the rate, until the estimate reaches its upper edge."""
    return sp.Piecewise((rate, estimate < upper), (0, True))


def estimates(signals) -> dict:
    """``Phi_hat'`` and ``Psi_hat_i'`` with projection (paper 000 eqs. 12-13)."""
    size = sp.Abs(s_eps_of(signals))
    found = {Phi_hat: Estimate(projected(eta * sp.Abs(signals.alpha) * size, Phi_hat, Phi_max), gain=eta,
                               start=START["Phi"], within=(Phi_min, Phi_max))}
    for i, (psi_hat, r_i) in enumerate(zip(Psi_hat, signals.r)):
        found[psi_hat] = Estimate(projected(Gamma[i] * sp.Abs(r_i) * size, psi_hat, Psi_max[i]), gain=Gamma[i],
                                  start=START["Psi"][i], within=(Psi_min[i], Psi_max[i]))
    return found


def robust_term(signals) -> sp.Expr:
    """``Phi_hat |alpha| + sum_i Psi_hat_i |r_i|``."""
    return Phi_hat * sp.Abs(signals.alpha) + sum(ph * sp.Abs(r) for ph, r in zip(Psi_hat, signals.r))


def weight(j) -> sp.Expr:
    """``D_jj = |Psi_k(j)|``, the weight of observer error j in V."""
    return sp.Abs(Psi[COUPLING[j]])


def claim_bound(s_eps) -> sp.Expr:
    return -k_d * s_eps**2 - sum(weight(j) * Q_z[j] * z**2 for j, z in enumerate(Z_tilde)) / 2


def common_hypotheses(signals) -> tuple:
    P = sp.diag(*P_z)
    return (
        Assumption("Phi projection", Phi_max >= Phi, "Phi_max >= Phi: the projection set holds the true value"),
        *[Assumption(f"Psi_{i + 1} projection", Psi_max[i] >= sp.Abs(Psi[i]), f"Psi_max_{i + 1} >= |Psi_{i + 1}|")
          for i in range(Q_COUNT)],
        Assumption("slope bounds", sp.And(1 / m_max <= Phi, Phi <= 1 / m_min), "Phi = 1/m, m in [m_min, m_max]"),
        matrix_inequality("observer dissipation", signals.B.T * P + P * signals.B, -sp.diag(*Q_z),
                          "B^T P_z + P_z B <= -Q_z (paper 000 A3)"),
    )


#: Design values, stated once (paper 000 section 4 where it states them; the rest ours, see the
#: example's ``choices``): the loop's defaults and the design checks' inputs.
DESIGN_VALUES = {k_d: 5.0, eta: 1.0, eps: 0.01, k_star: 2.5, lam: 5.0,
                 **dict(zip(Gamma, (1.0, 1.0, 1.0))), **dict(zip(P_z, (1.0, 1.0)))}
#: Q_z of assumption A3 (claim-only: the loop does not use it).
Q_VALUES = dict(zip(Q_z, (0.0, 0.0)))
#: Paper 000 section 4's projection sets for Phi_hat and Psi_hat_i.
PAPER_SETS = {Phi_min: 0.1, **dict(zip(Psi_min, (0.001, 0.001, 0.001))),
              Phi_max: 2.0, **dict(zip(Psi_max, (0.04, 0.2, 0.1)))}
#: The Psi upper edges widened to 1.2 times the largest true ``|Psi| = |Theta|/m`` over the slope bounds:
#: under our reading of the lost LuGre values the paper's edges exclude the true ``|Psi|`` (a finding).
PRESETS = {
    "paper": Preset(description="paper 000 section 4's projection sets"),
    "consistent": Preset(parameters={str(Psi_max[i]): max(PAPER_SETS[Psi_max[i]], 1.2 * abs(float(EXAMPLE.true_values[theta]))
                                                          / float(EXAMPLE.bounds.m[0]))
                                     for i, theta in enumerate(PLANT.parameters)},
                         description="Psi sets widened to hold the true |Psi|"),
}
T1 = Claim("T1", claim_bound(s_eps_of(SIGNALS)),
           "V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde (paper 000 theorem 1, eq. A.9)")


def observer_condition():
    """Assumption A3 at the design P_z, Q_z over |qdot| <= 10."""
    return check_observer_dissipation(PLANT.B, [DESIGN_VALUES[p] for p in P_z], [Q_VALUES[q] for q in Q_z],
                                      {PLANT.states[-1]: (-10.0, 10.0)})


def design_conditions() -> list:
    """Robust gain, the linear part, observer dissipation (A3) and the paper's projection sets."""
    return [check_robust_gain(DESIGN_VALUES[k_star], EXAMPLE.bounds), check_plant_linear_part(EXAMPLE),
            observer_condition(),
            *check_projection_sets(EXAMPLE, phi=(PAPER_SETS[Phi_min], PAPER_SETS[Phi_max]),
                                   psi_upper=[PAPER_SETS[p] for p in Psi_max])]


def observer_rates(loop) -> dict:
    """``{name: -D_jj P_j B_j(x)}`` in the loop's names: T1's observer term ``1/2 D_jj Q_j Z_tilde_j^2`` at
    the largest ``Q_j = -2 P_j B_j(x)`` that A3 allows at each point (``B`` diagonal), so that the property
    checks read the tightest claim the proof covers (the design's ``Q_z = 0`` would drop the term)."""
    return {f"observer_rate_{j + 1}": sp.sympify(-weight(j) * P_z[j] * SIGNALS.B[j, j]).xreplace(loop.realization)
            for j in range(P_COUNT)}


def claimed_dissipation(claim_id: str):
    """T1's or T2's rate inequality (the same) along a loop."""
    return lambda loop: Dissipation(
        rates=(("k_d", "s_eps"), *[(name, f"Ztilde_{j + 1}") for j, name in enumerate(observer_rates(loop))]),
        claim=f"{claim_id}: V' <= -k_d s_eps^2 - Z_tilde^T D Q_z Z_tilde/2, Q_z = -2 P_z B(x) (the largest A3 allows)")


def variants(claim: Claim, name: str) -> tuple:
    """The findings: the law read at a dense G and at a full B, each expected refuted."""
    return tuple(Variant(f"{name}-{label}", class_b_signals(P_COUNT, Q_COUNT, COUPLING, **{option: True}),
                         (replace(claim, id=f"{claim.id}-{label}", expect=REFUTED),))
                 for label, option in (("dense-G", "dense_G"), ("full-B", "full_B")))


def _declared():
    return declare(
        "jasim_t1",
        title="Theorem 1 (Jasim): observer-based robust adaptive law, dead-zone bounds known",
        source="paper 000 eqs. (10)-(13), reconstructed (THEORY.md)",
        example=EXAMPLE,
        command=lambda signals: -k_d * signals.s - (robust_term(signals) + k_star) * sat(signals.s / eps),
        estimates=estimates,
        observer=observer,
        design_values=DESIGN_VALUES,
        set_values=PAPER_SETS,
        claim_values=Q_VALUES,
        hypotheses=lambda signals: common_hypotheses(signals) + (
            Assumption("disturbance bound", sp.Abs(signals.d) <= rho, "|d(v)| <= rho"),
            Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min"),
        ),
        claims=(T1,),
        findings=variants(T1, "jasim_t1"),
        dissipation=claimed_dissipation("T1"),
        property_values=observer_rates,
        presets=PRESETS,
        preset="consistent",
        projection_source="paper 000 eqs. 12-13",
        design_conditions=design_conditions,
    )


def __getattr__(name):
    # CASE is declared on first use (a module's __getattr__, PEP 562): theorem 2's law imports this module
    # for its plant, update laws and claim, and loading it should not derive theorem 1's loop as well
    # (0.6 s of sympy at every `dzsym simulate jasim_t2`). Declared once, then an ordinary attribute.
    if name == "CASE":
        globals()["CASE"] = case = _declared()
        return case
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
