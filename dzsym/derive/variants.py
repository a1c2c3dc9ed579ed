"""Variants of a derivation built by transformation, never by retyping a law.

``with_exact_dead_zone`` replaces the bound ``|d| <= rho`` by the dead zone's own piecewise
``d(v)`` evaluated at the law's command, for finding how conservative a gain condition is.
``flip_rate`` and ``drop_hypothesis`` make the mutants the checker must refute.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation
from dzsym.errors import DerivationError
from dzsym.model.deadzone import dead_zone_disturbance

__all__ = ["with_exact_dead_zone", "flip_rate", "drop_hypothesis", "expect_refuted", "DEAD_ZONE_BREAKS"]

#: The unknown break points, as unknowns of a derivation with the exact dead zone.
DEAD_ZONE_BREAKS = (sp.Symbol("b_r", positive=True), sp.Symbol("b_l", negative=True))


def with_exact_dead_zone(derivation: Derivation, *, command, slope, disturbance, b_r_bounds, b_l_bounds,
                         name=None) -> Derivation:
    """``d`` becomes ``d(v)`` (paper 001 eq. 4) at the law's command, with ``b_r``, ``b_l`` in boxes.

    Parameters
    ----------
    derivation : Derivation
    command : Expr
        The law's dead-zone command ``v`` in the derivation's symbols.
    slope : Expr
        The derivation's slope ``m``; ``disturbance`` its symbol for ``d(v)``.
    b_r_bounds, b_l_bounds : (number, number)
        The boxes of the break points.
    """
    if disturbance not in derivation.declared:
        raise DerivationError(f"derivation {derivation.name!r} does not declare the disturbance {disturbance}")
    b_r, b_l = DEAD_ZONE_BREAKS
    d = disturbance
    exact = dead_zone_disturbance(command, b_r, b_l, slope)
    widened = replace(derivation, unknowns=derivation.unknowns + DEAD_ZONE_BREAKS)
    substituted = widened.substitute({d: exact}, name=name or f"{derivation.name}-exact-dead-zone")
    kept = tuple(h for h in substituted.hypotheses if d not in h.relation.free_symbols
                 and "disturbance" not in h.name)
    boxes = (
        Assumption("right break bounds", sp.And(b_r_bounds[0] <= b_r, b_r <= b_r_bounds[1]), "b_r in its bounds"),
        Assumption("left break bounds", sp.And(b_l_bounds[0] <= b_l, b_l <= b_l_bounds[1]), "b_l in its bounds"),
    )
    claims = tuple(replace(c, without=tuple(w for w in c.without if w in {h.name for h in kept}))
                   for c in substituted.claims)
    return replace(substituted, hypotheses=kept + boxes, claims=claims)


def flip_rate(derivation: Derivation, state, *, claim_id: str) -> Derivation:
    """The mutant whose update law for ``state`` has the wrong sign; its claim must be refuted."""
    mutant = derivation.with_rate(state, -derivation.dynamics[state], name=f"{derivation.name}-flip-{state}")
    return expect_refuted(mutant, claim_id, f"{claim_id}-flip-{state}")


def drop_hypothesis(derivation: Derivation, hypothesis: str, *, claim_id: str) -> Derivation:
    """The mutant that no longer assumes ``hypothesis``; its claim must be refuted."""
    derivation.hypothesis(hypothesis)  # names it or raises
    mutant = derivation.with_hypotheses(*[h for h in derivation.hypotheses if h.name != hypothesis],
                                        name=f"{derivation.name}-without-{hypothesis.replace(' ', '-')}")
    return expect_refuted(mutant, claim_id, f"{claim_id}-without-{hypothesis.replace(' ', '-')}")


def expect_refuted(derivation: Derivation, claim_id: str, new_id: str) -> Derivation:
    claim: Claim = derivation.claim(claim_id)
    return derivation.with_claims(replace(claim, id=new_id, expect=REFUTED))
