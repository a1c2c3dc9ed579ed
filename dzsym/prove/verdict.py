"""Verdicts: what was decided about a claim, how, and with what evidence."""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from dzsym.derive.derivation import PROVED, REFUTED, UNKNOWN

__all__ = ["RegionVerdict", "Verdict", "PROVED", "REFUTED", "UNKNOWN"]


@dataclass(frozen=True)
class RegionVerdict:
    """The outcome on one region of the nonsmooth case split."""

    conditions: str
    verdict: str
    method: str
    seconds: float
    blocks: int = 1


@dataclass(frozen=True)
class Verdict:
    """The outcome for one claim.

    ``counterexample`` maps symbol names to exact values (strings of rationals) and is only set
    when the point was re-evaluated exactly and confirmed: every hypothesis and sign assumption
    holds there and the residual is positive (its value is ``residual_value``).
    """

    derivation: str
    claim_id: str
    statement: str
    verdict: str
    method: str
    seconds: float
    expected: str
    lhs: sp.Expr
    bound: sp.Expr
    residual: sp.Expr
    hypotheses: tuple
    regions: tuple = ()
    counterexample: dict | None = None
    residual_value: str | None = None
    note: str = ""
    extras: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Proved when a proof was expected; refuted with a confirmed counterexample when expected."""
        if self.expected == REFUTED:
            return self.verdict == REFUTED and self.counterexample is not None
        return self.verdict == PROVED

    @property
    def status(self) -> str:
        """``pass``, ``FAIL`` (refuted or wrongly proved) or ``unknown``."""
        if self.passed:
            return "pass"
        if self.verdict == UNKNOWN:
            return "unknown"
        return "FAIL"

    def counterexample_floats(self) -> dict | None:
        if self.counterexample is None:
            return None
        return {name: float(sp.Rational(value)) for name, value in self.counterexample.items()}
