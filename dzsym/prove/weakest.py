"""The weakest condition on one design parameter under which a claim holds.

Notes
-----
Bisection on the parameter, each step a full decision by :func:`dzsym.prove.check.prove_claim`
with the parameter fixed to an exact rational: the result is an interval ``(refuted_at,
proved_at]`` whose upper end is proved and whose lower end is refuted with a confirmed
counterexample (or unknown, which stops the search). It assumes the claim is monotone in the
parameter over the interval searched, which the two end verdicts make visible.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction

import sympy as sp

from dzsym.derive.case import Study
from dzsym.derive.derivation import PROVED, REFUTED, Derivation
from dzsym.errors import DerivationError
from dzsym.prove.check import ProverSettings, prove_claim

__all__ = ["WeakestCondition", "run_study", "weakest_condition", "weakest_row",
           "run_weakest_studies"]


@dataclass(frozen=True)
class WeakestCondition:
    """The smallest value of ``parameter`` found to make the claim hold, with its evidence."""

    derivation: str
    claim_id: str
    parameter: str
    proved_at: float | None
    refuted_at: float | None
    steps: int
    counterexample: dict | None
    note: str = ""

    @property
    def threshold(self) -> float | None:
        return self.proved_at


def weakest_condition(
    derivation: Derivation,
    claim_id: str,
    parameter: sp.Symbol,
    *,
    low: float,
    high: float,
    tolerance: float = 1e-3,
    without=(),
    settings: ProverSettings | None = None,
) -> WeakestCondition:
    """Bisect ``parameter`` in ``[low, high]`` for the smallest value at which ``claim_id`` is proved.

    ``without`` names hypotheses on the parameter to drop (the paper's own condition on it,
    for instance ``"robust gain"``), so that only the bisection fixes it.
    """
    if parameter not in derivation.declared:
        raise DerivationError(f"{parameter} is not a symbol of derivation {derivation.name!r}")
    claim = derivation.claim(claim_id)
    for name in without:
        derivation.hypothesis(name)  # names it or raises
    kept = [h for h in derivation.hypotheses if h.name not in set(without)]
    claim = replace(claim, without=tuple(w for w in claim.without if w not in set(without)), expect=PROVED)
    base = derivation.with_hypotheses(*kept).with_claims(claim)
    settings = settings or ProverSettings(cross_check=False)

    def decide(value):
        fixed = base.substitute({parameter: sp.Rational(Fraction(value).limit_denominator(10**9))})
        return prove_claim(fixed, claim.id, settings)

    steps = 2
    top, bottom = decide(high), decide(low)
    if top.verdict != PROVED:
        return WeakestCondition(derivation.name, claim_id, str(parameter), None, None, steps,
                                top.counterexample, f"not proved even at {parameter} = {high}: {top.verdict}")
    if bottom.verdict == PROVED:
        return WeakestCondition(derivation.name, claim_id, str(parameter), low, None, steps, None,
                                f"proved already at the lower end {parameter} = {low}")
    if bottom.verdict != REFUTED:
        return WeakestCondition(derivation.name, claim_id, str(parameter), high, None, steps, None,
                                f"undecided at {parameter} = {low}")
    counterexample = bottom.counterexample
    while high - low > tolerance * max(1.0, abs(high)):
        middle = (low + high) / 2
        outcome = decide(middle)
        steps += 1
        if outcome.verdict == PROVED:
            high = middle
        elif outcome.verdict == REFUTED:
            low, counterexample = middle, outcome.counterexample
        else:
            return WeakestCondition(derivation.name, claim_id, str(parameter), high, low, steps, counterexample,
                                    f"undecided at {parameter} = {middle}")
    return WeakestCondition(derivation.name, claim_id, str(parameter), high, low, steps, counterexample)


def run_study(study: Study, settings: ProverSettings | None = None) -> WeakestCondition:
    """Decide a case's :class:`~dzsym.derive.case.Study` by :func:`weakest_condition`."""
    return weakest_condition(study.derivation, study.claim_id, study.parameter, low=study.low, high=study.high,
                             tolerance=study.tolerance, without=study.without, settings=settings)


def weakest_row(study: Study, result: WeakestCondition) -> dict:
    """One study's outcome as plain data: the weakest value, the paper's, their ratio and a status."""
    weakest = result.proved_at
    ratio = study.paper_value / weakest if weakest is not None and weakest > 0 else None
    decided = weakest is not None and not result.note.startswith(("undecided", "not proved"))
    return {
        "study": study.label, "claim": study.claim_id, "parameter": result.parameter, "weakest": weakest,
        "refuted_below": result.refuted_at, "paper_condition": study.paper_value, "paper_over_weakest": ratio,
        "steps": result.steps, "counterexample_below": result.counterexample, "note": result.note,
        "status": "pass" if decided else "unknown",
    }


def run_weakest_studies(studies, settings: ProverSettings | None = None, progress=None) -> list:
    """Run each study; ``progress(row)`` is called after each. Returns the rows of :func:`weakest_row`."""
    rows = []
    for study in studies:
        row = weakest_row(study, run_study(study, settings))
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows
