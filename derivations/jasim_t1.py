"""Theorem 1 of paper 000 (Jasim), reconstructed: dead-zone bounds known.

    v = -k_d s - (Phi_hat |alpha| + sum_i Psi_hat_i |r_i| + k*) sat(s/eps),   k* >= rho/m_min
    Z_hat' = B(x) Z_hat + a(x) + P_z^-1 G(x) sgn(Psi) s_eps                      (observer)
    Phi_hat' = eta |alpha| |s_eps|       while Phi_hat < Phi_max, else 0        (projection)
    Psi_hat_i' = Gamma_i |r_i| |s_eps|   while Psi_hat_i < Psi_max_i, else 0
    V = s_eps^2/(2 w m) + (Phi - Phi_hat)^2/(2 eta) + sum_i (|Psi_i| - Psi_hat_i)^2/(2 Gamma_i)
        + 1/2 Z_tilde^T D P_z Z_tilde,   D = diag(|Psi_k(j)|)
    claim T1:  V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde

The observer and the Phi/Psi update laws are shared with theorem 2 (``jasim_t2``), which
imports them from here. The findings T1-dense-G and T1-full-B rebuild the same law without the
structure the proof needs (one nonzero per row of G; B diagonal) and are expected to be refuted.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from dzsym.derive.assumptions import matrix_inequality
from dzsym.derive.case import Case, Dissipation, Preset
from dzsym.derive.class_b import (
    class_b_closed_loop,
    class_b_signals,
    filtered_error_rate,
    observer_error_rates,
)
from dzsym.derive.closed_loop import AdaptiveLaw
from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation
from dzsym.model.conditions import (
    check_observer_dissipation,
    check_plant_linear_part,
    check_projection_sets,
    check_robust_gain,
)
from dzsym.model.examples import lugre_link_example
from dzsym.model.filtered_error import sat, tuning_error

EXAMPLE = lugre_link_example()
PLANT = EXAMPLE.plant
P_COUNT, Q_COUNT = len(PLANT.unmeasured), len(PLANT.parameters)
COUPLING = PLANT.coupling_columns()
#: sgn(Psi) = sgn(Theta) (Phi > 0), known by assumption A4.
PSI_SIGNS = PLANT.parameter_signs

k_d, eta, eps, k_star, lam = sp.symbols("k_d eta epsilon k_star lambda", positive=True)
w = sp.Symbol("w", positive=True)
Gamma = sp.symbols(f"Gamma_1:{Q_COUNT + 1}", positive=True)
P_z = sp.symbols(f"P_1:{P_COUNT + 1}", positive=True)
Q_z = sp.symbols(f"Q_1:{P_COUNT + 1}", nonnegative=True)
Phi_max = sp.Symbol("Phi_max", positive=True)
Psi_max = sp.symbols(f"Psimax_1:{Q_COUNT + 1}", positive=True)
Phi_min, Psi_min = sp.Symbol("Phi_min", positive=True), sp.symbols(f"Psimin_1:{Q_COUNT + 1}", positive=True)
m_min, m_max, rho = sp.symbols("m_min m_max rho", positive=True)

Phi_hat = sp.Symbol("Phihat", real=True)
Psi_hat = sp.symbols(f"Psihat_1:{Q_COUNT + 1}", real=True)
Z_tilde = sp.symbols(f"Ztilde_1:{P_COUNT + 1}", real=True)
#: The unknown Phi = 1/m and Psi = Phi Theta, with the known signs as assumptions.
Phi = sp.Symbol("Phi", positive=True)
Psi = tuple(sp.Symbol(f"Psi_{i + 1}", positive=True) if sign > 0 else sp.Symbol(f"Psi_{i + 1}", negative=True)
            for i, sign in enumerate(PSI_SIGNS))

SIGNALS = class_b_signals(P_COUNT, Q_COUNT, COUPLING)


def observer(signals, s_eps, *, correction=True) -> dict:
    """``Z_hat' = B Z_hat + a + P_z^-1 G sgn(Psi) s_eps`` (paper 000 eq. 11)."""
    G, B = signals.G, signals.B
    rates = {}
    for j, z_hat in enumerate(signals.Z_hat):
        rate = sum(B[j, k] * signals.Z_hat[k] for k in range(P_COUNT)) + signals.a[j]
        if correction:
            rate += sum(G[j, k] * PSI_SIGNS[k] for k in range(Q_COUNT)) * s_eps / P_z[j]
        rates[z_hat] = rate
    return rates


def projected(rate, estimate, upper):
    """The projection of paper 000 eqs. (12)-(13): the rate, until the estimate reaches its upper edge."""
    return sp.Piecewise((rate, estimate < upper), (0, True))


def parameter_updates(signals, s_eps) -> dict:
    """``Phi_hat'`` and ``Psi_hat_i'`` with projection (paper 000 eqs. 12-13)."""
    updates = {Phi_hat: projected(eta * sp.Abs(signals.alpha) * sp.Abs(s_eps), Phi_hat, Phi_max)}
    for i, (psi_hat, r_i) in enumerate(zip(Psi_hat, signals.r)):
        updates[psi_hat] = projected(Gamma[i] * sp.Abs(r_i) * sp.Abs(s_eps), psi_hat, Psi_max[i])
    return updates


def robust_term(signals) -> sp.Expr:
    """``Phi_hat |alpha| + sum_i Psi_hat_i |r_i|``."""
    return Phi_hat * sp.Abs(signals.alpha) + sum(ph * sp.Abs(r) for ph, r in zip(Psi_hat, signals.r))


def law(signals=SIGNALS, *, correction=True) -> AdaptiveLaw:
    s_eps = tuning_error(signals.s, eps)
    command = -k_d * signals.s - (robust_term(signals) + k_star) * sat(signals.s / eps)
    return AdaptiveLaw(
        name="jasim_t1",
        title="Theorem 1 (Jasim): observer-based robust adaptive law, dead-zone bounds known",
        source="paper 000 eqs. (10)-(13), reconstructed (THEORY.md)",
        plant_class="B",
        command=command,
        estimates=parameter_updates(signals, s_eps),
        observer=observer(signals, s_eps, correction=correction),
        estimate_sets={Phi_hat: (Phi_min, Phi_max), **{ph: (Psi_min[i], Psi_max[i]) for i, ph in enumerate(Psi_hat)}},
        design=(k_d, eta, eps, k_star, lam, *Gamma, *P_z),
    )


LAW = law()


def weight(j) -> sp.Expr:
    """``D_jj = |Psi_k(j)|``, the weight of observer error j in V."""
    return sp.Abs(Psi[COUPLING[j]])


def lyapunov(s_eps, slope_inverse, psi, z_tilde) -> sp.Expr:
    """``V`` of theorem 1 without its ``beta`` term (theorem 2 adds it)."""
    return (
        s_eps**2 * slope_inverse / (2 * w)
        + (slope_inverse - Phi_hat) ** 2 / (2 * eta)
        + sum((sp.Abs(ps) - ph) ** 2 / (2 * g) for ps, ph, g in zip(psi, Psi_hat, Gamma))
        + sum(sp.Abs(psi[COUPLING[j]]) * P_z[j] * z**2 for j, z in enumerate(z_tilde)) / 2
    )


def claim_bound(s_eps) -> sp.Expr:
    return -k_d * s_eps**2 - sum(weight(j) * Q_z[j] * z**2 for j, z in enumerate(Z_tilde)) / 2


def observer_dissipation(signals) -> Assumption:
    """``B^T P_z + P_z B <= -Q_z`` at the point (assumption A3)."""
    P = sp.diag(*P_z)
    return matrix_inequality("observer dissipation", signals.B.T * P + P * signals.B, -sp.diag(*Q_z),
                             "B^T P_z + P_z B <= -Q_z (paper 000 A3)")


def common_hypotheses(signals) -> tuple:
    return (
        Assumption("Phi projection", Phi_max >= Phi, "Phi_max >= Phi: the projection set holds the true value"),
        *[Assumption(f"Psi_{i + 1} projection", Psi_max[i] >= sp.Abs(Psi[i]), f"Psi_max_{i + 1} >= |Psi_{i + 1}|")
          for i in range(Q_COUNT)],
        Assumption("slope bounds", sp.And(1 / m_max <= Phi, Phi <= 1 / m_min), "Phi = 1/m, m in [m_min, m_max]"),
        observer_dissipation(signals),
    )


def pointwise(signals, the_law: AdaptiveLaw) -> dict:
    """The closed-loop rates of ``s``, the estimates and the observer errors at a point."""
    dynamics = {signals.s: filtered_error_rate(signals, Z_tilde, the_law.command, w=w, Phi=Phi, Psi=Psi)}
    dynamics.update(the_law.estimates)
    observer_rates = list(the_law.observer.values())
    dynamics.update(dict(zip(Z_tilde, observer_error_rates(signals, Z_tilde, observer_rates))))
    return dynamics


def derivation(*, dense_G=False, full_B=False, correction=True, name="jasim_t1", claim_id="T1",
               expect="proved", the_law: AdaptiveLaw | None = None) -> Derivation:
    """The pointwise derivation of T1; the options rebuild it without the structure it needs."""
    signals = class_b_signals(P_COUNT, Q_COUNT, COUPLING, dense_G=dense_G, full_B=full_B)
    the_law = law(signals, correction=correction) if the_law is None else the_law
    s_eps = tuning_error(signals.s, eps)
    return Derivation(
        name=name,
        title=the_law.title,
        source=the_law.source,
        dynamics=pointwise(signals, the_law),
        lyapunov=lyapunov(s_eps, Phi, Psi, Z_tilde),
        signals=signals.all,
        unknowns=(Phi, *Psi, signals.d),
        design=(k_d, eta, eps, k_star, w, *Gamma, *P_z, *Q_z, Phi_max, *Psi_max, m_min, m_max, rho),
        hypotheses=common_hypotheses(signals) + (
            Assumption("disturbance bound", sp.Abs(signals.d) <= rho, "|d(v)| <= rho"),
            Assumption("robust gain", k_star >= rho / m_min, "k* >= rho/m_min"),
        ),
        claims=(Claim(claim_id, claim_bound(s_eps),
                      "V' <= -k_d s_eps^2 - 1/2 Z_tilde^T D Q_z Z_tilde (paper 000 theorem 1, eq. A.9)",
                      expect=expect),),
    )


def derivations() -> list:
    return [
        derivation(),
        derivation(dense_G=True, name="jasim_t1-dense-G", claim_id="T1-dense-G", expect=REFUTED),
        derivation(full_B=True, name="jasim_t1-full-B", claim_id="T1-full-B", expect=REFUTED),
    ]


#: Design values, stated once (paper 000 section 4 where it states them; the rest ours, see the
#: example's ``choices``): the loop's defaults and the design checks' inputs.
DESIGN_VALUES = {k_d: 5.0, eta: 1.0, eps: 0.01, k_star: 2.5, lam: 5.0,
                 **dict(zip(Gamma, (1.0, 1.0, 1.0))), **dict(zip(P_z, (1.0, 1.0)))}
#: Q_z of assumption A3 (claim-only: the loop does not use it).
Q_VALUES = dict(zip(Q_z, (0.0, 0.0)))
#: Paper 000 section 4's projection sets for Phi_hat and Psi_hat_i.
PAPER_SETS = {Phi_min: 0.1, **dict(zip(Psi_min, (0.001, 0.001, 0.001))),
              Phi_max: 2.0, **dict(zip(Psi_max, (0.04, 0.2, 0.1)))}


def consistent_sets() -> dict:
    """The Psi upper edges widened to 1.2 times the largest true ``|Psi| = |Theta|/m`` over the slope bounds.

    Under our reading of the lost LuGre values the paper's Psi upper edges exclude the true ``|Psi|``
    (a finding); these sets make the theorem's hypothesis hold.
    """
    m_lo = float(EXAMPLE.bounds.m[0])
    return {str(Psi_max[i]): max(PAPER_SETS[Psi_max[i]], 1.2 * abs(float(EXAMPLE.true_values[theta])) / m_lo)
            for i, theta in enumerate(PLANT.parameters)}


PRESETS = {
    "paper": Preset(description="paper 000 section 4's projection sets"),
    "consistent": Preset(parameters=consistent_sets(), description="Psi sets widened to hold the true |Psi|"),
}


def physical_lyapunov(slope, z_tilde, s_eps_expr) -> sp.Expr:
    """The proof's V along the loop: ``Phi = 1/m``, ``Psi = Theta/m`` in the loop's own parameters (so a run
    with another ``Theta`` has its own V), ``w`` the plant's input gain."""
    psi = [theta / slope for theta in PLANT.parameters]
    return lyapunov(s_eps_expr, 1 / slope, psi, z_tilde).subs(w, PLANT.input_gain)


def initial_estimates(the_law: AdaptiveLaw) -> dict:
    start = EXAMPLE.initial_estimates
    values = {Phi_hat: start["Phi"], **dict(zip(Psi_hat, start["Psi"])),
              **dict(zip(the_law.observer, start["Z_hat"]))}
    if "beta" in start:
        values[sp.Symbol("betahat", real=True)] = start["beta"]
    return values


def closed_loop(*, the_law: AdaptiveLaw = LAW, design_values=None, extra_sets=None, extra_lyapunov=0):
    """Theorem 1's law on the LuGre link (paper 000 section 4) with the true dead zone and the paper's sets."""
    design_values = DESIGN_VALUES if design_values is None else design_values
    s_eps = tuning_error(SIGNALS.s, eps)
    return class_b_closed_loop(
        the_law, EXAMPLE, SIGNALS, lam=lam, eps=eps, sign_values={},
        lyapunov_terms=lambda slope, z_tilde: physical_lyapunov(slope, z_tilde, s_eps) + extra_lyapunov,
        design_values=design_values, initial_estimates=initial_estimates(the_law),
        set_values={**PAPER_SETS, **(extra_sets or {})},
        unknowns={"Phi": Phi, "Psi": Psi, "w": w, "Z_tilde": Z_tilde},
    )


def observer_condition():
    """Assumption A3 at the design P_z, Q_z over |qdot| <= 10."""
    speed = PLANT.states[-1]
    return check_observer_dissipation(PLANT.B, [DESIGN_VALUES[p] for p in P_z], [Q_VALUES[q] for q in Q_z],
                                      {speed: (-10.0, 10.0)})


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


def claimed_dissipation(claim_id: str, loop) -> tuple:
    """``(Dissipation, property values)`` of T1 or T2 (the same rate inequality) along ``loop``."""
    rates = observer_rates(loop)
    return (Dissipation(rates=(("k_d", "s_eps"), *[(name, f"Ztilde_{j + 1}") for j, name in enumerate(rates)]),
                        claim=f"{claim_id}: V' <= -k_d s_eps^2 - Z_tilde^T D Q_z Z_tilde/2, Q_z = -2 P_z B(x) "
                        "(the largest A3 allows)"), rates)


def rebuild(the_law: AdaptiveLaw) -> Case:
    """The case with its derivation and loop built from ``the_law`` (a mutant of theorem 1's law)."""
    return replace(CASE, derivations=(derivation(the_law=the_law),), loop=closed_loop(the_law=the_law),
                   law=the_law)


LOOP = closed_loop()
DISSIPATION, OBSERVER_RATES = claimed_dissipation("T1", LOOP)

CASE = Case(
    name="jasim_t1",
    title=LAW.title,
    source=LAW.source,
    projection_source="paper 000 eqs. 12-13",
    derivations=derivations(),
    loop=LOOP,
    bounds=EXAMPLE.bounds,
    state_box=EXAMPLE.state_box,
    tied_states=EXAMPLE.tied_states,
    properties=("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate"),
    dissipation=DISSIPATION,
    property_values=OBSERVER_RATES,
    horizons=EXAMPLE.horizons,
    presets=PRESETS,
    preset="consistent",
    design_conditions=design_conditions,
    hypothesis_values=EXAMPLE.bounds.named_values(),
    law=LAW,
    rebuild=rebuild,
)
