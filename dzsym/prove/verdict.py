"""Verdicts: what was decided about a claim, how, and with what evidence."""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from dzsym.derive.derivation import ERROR, PROVED, REFUTED, UNKNOWN, VACUOUS
from dzsym.derive.notebook import verdict_html

__all__ = ["Premises", "RegionVerdict", "Verdict", "PROVED", "REFUTED", "UNKNOWN", "VACUOUS", "ERROR"]


@dataclass(frozen=True)
class Premises:
    """What a claim was decided under: shown beside every verdict.

    Parameters
    ----------
    lyapunov : Expr
        The candidate ``V``.
    rates : tuple of (Symbol, Expr)
        The closed-loop rates, in the derivation's order.
    hypotheses : tuple of Assumption
        The hypotheses the claim assumes (the derivation's, less ``dropped``, plus ``added``).
    assumptions : tuple of (str, tuple of str)
        Each symbol's name and its sign assumptions (``("positive",)``, ``()`` for a real symbol).
    dropped, added : tuple of Assumption
        The claim's difference from the derivation's hypotheses (its ``without`` and ``extra``).
    lhs_given : bool
        The claim bounds a left side of its own rather than ``V'``.
    """

    lyapunov: sp.Expr
    rates: tuple
    hypotheses: tuple
    assumptions: tuple
    dropped: tuple = ()
    added: tuple = ()
    lhs_given: bool = False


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

    ``verdict`` is ``proved``, ``refuted``, ``unknown``, ``vacuous`` (the premises are
    unsatisfiable: ``note`` names the smallest conflicting set) or ``error`` (``note`` has the
    one-line reason). ``premises`` records what was assumed (:class:`Premises`).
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
    premises: Premises | None = None

    def _repr_html_(self) -> str:
        return verdict_html(self)

    @property
    def passed(self) -> bool:
        """Proved when a proof was expected; refuted with a confirmed counterexample when expected."""
        if self.expected == REFUTED:
            return self.verdict == REFUTED and self.counterexample is not None
        return self.verdict == PROVED

    @property
    def status(self) -> str:
        """``pass``, ``FAIL`` (refuted, wrongly proved, vacuous or an error) or ``unknown``.

        ``vacuous`` (contradictory premises) and ``error`` (the provers failed) are never a pass.
        """
        if self.passed:
            return "pass"
        if self.verdict == UNKNOWN:
            return "unknown"
        return "FAIL"

    def counterexample_floats(self) -> dict | None:
        if self.counterexample is None:
            return None
        return {name: float(sp.Rational(value)) for name, value in self.counterexample.items()}
