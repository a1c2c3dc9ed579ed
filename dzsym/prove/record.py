"""Derivation records: V', the residual grouped into terms, hypotheses, verdict, time, counterexample.

As terminal text, Markdown with LaTeX (sympy's printer) for a paper's appendix, and JSON.
"""

from __future__ import annotations

import json

import sympy as sp

from dzsym.prove.verdict import Verdict

__all__ = ["grouped_residual", "record_text", "record_markdown", "record_latex", "verdicts_json", "verdict_dict"]


def grouped_residual(verdict: Verdict) -> sp.Expr:
    """The residual ``V' - W`` with its terms collected by the nonsmooth atoms and states they multiply."""
    residual = sp.expand(verdict.residual)
    atoms = sorted(residual.atoms(sp.Abs, sp.sign, sp.Piecewise), key=sp.default_sort_key)
    return sp.collect(residual, atoms) if atoms else residual


def verdict_dict(verdict: Verdict) -> dict:
    return {
        "id": verdict.claim_id,
        "derivation": verdict.derivation,
        "statement": verdict.statement,
        "verdict": verdict.verdict,
        "expected": verdict.expected,
        "status": verdict.status,
        "method": verdict.method,
        "seconds": round(verdict.seconds, 4),
        "counterexample": verdict.counterexample,
        "residual_at_counterexample": verdict.residual_value,
        "hypotheses": list(verdict.hypotheses),
        "regions": len(verdict.regions),
        "bound": str(verdict.bound),
        "note": verdict.note,
    }


def verdicts_json(verdicts, **extra) -> str:
    return json.dumps({"claims": [verdict_dict(v) for v in verdicts], **extra}, indent=2)


def record_text(verdict: Verdict, *, full=False) -> str:
    lines = [
        f"{verdict.claim_id} [{verdict.derivation}]: {verdict.verdict} (expected {verdict.expected}) "
        f"-> {verdict.status}   {verdict.seconds:.2f} s",
        f"  claim: {verdict.statement}",
        f"  method: {verdict.method}",
        f"  hypotheses: {', '.join(verdict.hypotheses) or '(sign assumptions only)'}",
    ]
    if full:
        lines.append(f"  V' = {verdict.lhs}")
        lines.append(f"  bound W = {verdict.bound}")
        lines.append(f"  V' - W = {grouped_residual(verdict)}")
        for region in verdict.regions:
            lines.append(f"    region [{region.verdict}, {region.method}, {region.seconds:.2f} s]: {region.conditions}")
    if verdict.counterexample:
        point = ", ".join(f"{k} = {v}" for k, v in verdict.counterexample.items())
        lines.append(f"  counterexample (re-evaluated exactly; V' - W = {verdict.residual_value} > 0): {point}")
    if verdict.note:
        lines.append(f"  note: {verdict.note}")
    return "\n".join(lines)


def record_latex(verdict: Verdict) -> str:
    """A LaTeX fragment for an appendix: the claim, V', the residual and the verdict."""
    parts = [
        rf"\paragraph{{Claim {verdict.claim_id} ({verdict.derivation})}} {verdict.statement}.",
        r"\begin{align*}",
        rf"\dot V &= {sp.latex(verdict.lhs)} \\",
        rf"W &= {sp.latex(verdict.bound)} \\",
        rf"\dot V - W &= {sp.latex(grouped_residual(verdict))}",
        r"\end{align*}",
        rf"Verdict: \textbf{{{verdict.verdict}}} by {verdict.method} in {verdict.seconds:.2f}\,s.",
    ]
    if verdict.counterexample:
        point = ", ".join(rf"{sp.latex(sp.Symbol(k))} = {sp.latex(sp.Rational(v))}"
                          for k, v in verdict.counterexample.items())
        parts.append(rf"Counterexample (confirmed exactly, $\dot V - W = {sp.latex(sp.Rational(verdict.residual_value))}$): ${point}$.")
    return "\n".join(parts)


def record_markdown(verdict: Verdict) -> str:
    lines = [
        f"### {verdict.claim_id} ({verdict.derivation}): {verdict.verdict}",
        "",
        f"{verdict.statement}",
        "",
        f"- expected: {verdict.expected}; status: **{verdict.status}**",
        f"- method: {verdict.method}; time: {verdict.seconds:.2f} s",
        f"- hypotheses: {', '.join(verdict.hypotheses) or 'sign assumptions only'}",
        "",
        f"$$\\dot V = {sp.latex(verdict.lhs)}$$",
        "",
        f"$$W = {sp.latex(verdict.bound)}$$",
        "",
        f"$$\\dot V - W = {sp.latex(grouped_residual(verdict))}$$",
    ]
    if verdict.counterexample:
        point = ", ".join(f"{k} = {v}" for k, v in verdict.counterexample.items())
        lines += ["", f"Counterexample (re-evaluated exactly, V' - W = {verdict.residual_value}): {point}"]
    if verdict.note:
        lines += ["", f"Note: {verdict.note}"]
    return "\n".join(lines) + "\n"
