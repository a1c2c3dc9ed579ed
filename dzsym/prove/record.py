"""Derivation records: what was assumed, V', the residual grouped into terms, verdict, time, counterexample.

As terminal text, Markdown with LaTeX (sympy's printer) for a paper's appendix, LaTeX, and JSON.
Every format shows the claim's premises (:class:`~dzsym.prove.verdict.Premises`): ``V``, the
closed-loop rates, each hypothesis as a formula with its name, the symbols' sign assumptions, and
the hypotheses the claim drops (``without``) or adds (``extra``) relative to its derivation.
"""

from __future__ import annotations

import json

import sympy as sp

from dzsym.prove.verdict import Verdict

__all__ = ["grouped_residual", "record_text", "record_markdown", "record_latex", "verdicts_json", "verdict_dict",
           "premises_dict", "latex_escape"]

_LATEX_SPECIALS = {
    "\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "_": r"\_", "&": r"\&", "#": r"\#", "%": r"\%",
    "$": r"\$", "^": r"\textasciicircum{}", "~": r"\textasciitilde{}",
}


def latex_escape(text: str) -> str:
    """``text`` safe in LaTeX text mode: ``\\ { } _ & # % $ ^ ~`` escaped."""
    return "".join(_LATEX_SPECIALS.get(ch, ch) for ch in str(text))


def grouped_residual(verdict: Verdict) -> sp.Expr:
    """The residual ``V' - W`` with its terms collected by the nonsmooth atoms and states they multiply."""
    residual = sp.expand(verdict.residual)
    atoms = sorted(residual.atoms(sp.Abs, sp.sign, sp.Piecewise), key=sp.default_sort_key)
    return sp.collect(residual, atoms) if atoms else residual


def _named(assumptions) -> list:
    return [{"name": h.name, "formula": str(h.relation)} for h in assumptions]


def premises_dict(verdict: Verdict) -> dict | None:
    """The claim's premises as plain data (``None`` for a verdict made without them)."""
    premises = verdict.premises
    if premises is None:
        return None
    return {
        "lyapunov": str(premises.lyapunov),
        "rates": {str(state): str(rate) for state, rate in premises.rates},
        "hypotheses": _named(premises.hypotheses),
        "assumptions": {name: list(facts) for name, facts in premises.assumptions},
        "dropped": _named(premises.dropped),
        "added": _named(premises.added),
    }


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
        "region_methods": [r.method for r in verdict.regions],
        "bound": str(verdict.bound),
        "note": verdict.note,
        "coordinates": verdict.extras.get("coordinates"),
        "premises": premises_dict(verdict),
        # Smooth functions: the facts the provers were given, the abstraction and the boxes decided.
        "facts": verdict.extras.get("facts", []),
        "abstraction": verdict.extras.get("abstraction", {}),
        "boxes": verdict.extras.get("boxes"),
    }


def verdicts_json(verdicts, **extra) -> str:
    return json.dumps({"claims": [verdict_dict(v) for v in verdicts], **extra}, indent=2)


def _facts_text(facts) -> str:
    return ", ".join(facts) or "real"


def _premises_text(verdict: Verdict) -> list:
    premises = verdict.premises
    if premises is None:
        return []
    lines = ["  premises:", f"    V = {premises.lyapunov}"]
    lines += [f"    {state}' = {rate}" for state, rate in premises.rates]
    for h in premises.hypotheses:
        lines.append(f"    hypothesis {h.name!r}: {h.relation}")
    if not premises.hypotheses:
        lines.append("    hypotheses: none (sign assumptions only)")
    lines.append("    sign assumptions: " + "; ".join(f"{name} {_facts_text(facts)}"
                                                       for name, facts in premises.assumptions))
    for h in premises.dropped:
        lines.append(f"    dropped (without) {h.name!r}: {h.relation}")
    for h in premises.added:
        lines.append(f"    added (extra) {h.name!r}: {h.relation}")
    return lines


def record_text(verdict: Verdict, *, full=False) -> str:
    lines = [
        f"{verdict.claim_id} [{verdict.derivation}]: {verdict.verdict} (expected {verdict.expected}) "
        f"-> {verdict.status}   {verdict.seconds:.2f} s",
        f"  claim: {verdict.statement}",
        f"  method: {verdict.method}",
        f"  hypotheses: {', '.join(verdict.hypotheses) or '(sign assumptions only)'}",
    ]
    lines += _premises_text(verdict)
    if full:
        lines.append(f"  V' = {verdict.lhs}")
        lines.append(f"  bound W = {verdict.bound}")
        lines.append(f"  V' - W = {grouped_residual(verdict)}")
        for region in verdict.regions:
            lines.append(f"    region [{region.verdict}, {region.method}, {region.seconds:.2f} s]: {region.conditions}")
    lines += _smooth_text(verdict)
    if verdict.counterexample:
        point = ", ".join(f"{k} = {v}" for k, v in verdict.counterexample.items())
        lines.append(f"  counterexample (re-evaluated exactly; V' - W = {verdict.residual_value} > 0): {point}")
    if verdict.note:
        lines.append(f"  note: {verdict.note}")
    return "\n".join(lines)


def _smooth_text(verdict: Verdict) -> list:
    """The facts supplied for smooth functions (each with its source) and the boxes decided, as text lines."""
    facts = verdict.extras.get("facts", [])
    lines = []
    if facts:
        names = ", ".join(f"{v} = {a}" for v, a in verdict.extras.get("abstraction", {}).items())
        lines.append(f"  smooth functions, abstracted: {names}")
        lines += [f"    fact {f['name']!r}: {f['statement']} ({f['source']})" for f in facts]
    boxes = verdict.extras.get("boxes")
    if boxes:
        lines.append(f"  branch and bound: {boxes['verdict']} on {boxes['boxes']} boxes in {boxes['seconds']} s: "
                     f"{boxes['reason']}")
    return lines


def _latex_premises(verdict: Verdict, *, markdown: bool) -> list:
    """The premises as LaTeX (``markdown``: as Markdown list items with inline math)."""
    premises = verdict.premises
    if premises is None:
        return []
    math = [rf"V = {sp.latex(premises.lyapunov)}"]
    math += [rf"\dot{{{sp.latex(state)}}} = {sp.latex(rate)}" for state, rate in premises.rates]

    def item(label, h):
        name = h.name if markdown else latex_escape(h.name)
        return f"{label} {name}: ${sp.latex(h.relation)}$"

    items = [item("hypothesis", h) for h in premises.hypotheses] or ["hypotheses: none (sign assumptions only)"]
    items.append("sign assumptions: " + "; ".join(
        f"${sp.latex(sp.Symbol(name))}$ {_facts_text(facts)}" for name, facts in premises.assumptions))
    items += [item("dropped (without)", h) for h in premises.dropped]
    items += [item("added (extra)", h) for h in premises.added]
    if markdown:
        return ["Premises:", ""] + [f"- ${m}$" for m in math] + [f"- {i}" for i in items] + [""]
    return ([r"Premises:", r"\begin{align*}", " \\\\\n".join(math), r"\end{align*}", r"\begin{itemize}"]
            + [rf"\item {i}" for i in items] + [r"\end{itemize}"])


def _latex_value(value: str) -> str:
    """A residual value: a rational, or a smooth function's exact value with its enclosure (``... in [a, b]``)."""
    exact, _, enclosure = str(value).partition(" in ")
    try:
        text = sp.latex(sp.sympify(exact))
    except (sp.SympifyError, TypeError, SyntaxError):
        return latex_escape(value)
    return f"{text} \\in {enclosure}" if enclosure else text


def record_latex(verdict: Verdict) -> str:
    """A LaTeX fragment for an appendix: the premises, the claim, V', the residual and the verdict.

    Text is escaped (:func:`latex_escape`); it needs ``amsmath`` for ``align*``.
    """
    parts = [
        rf"\paragraph{{Claim {latex_escape(verdict.claim_id)} ({latex_escape(verdict.derivation)})}} "
        rf"{latex_escape(verdict.statement)}.",
    ]
    parts += _latex_premises(verdict, markdown=False)
    parts += [
        r"\begin{align*}",
        rf"\dot V &= {sp.latex(verdict.lhs)} \\",
        rf"W &= {sp.latex(verdict.bound)} \\",
        rf"\dot V - W &= {sp.latex(grouped_residual(verdict))}",
        r"\end{align*}",
        rf"Verdict: \textbf{{{latex_escape(verdict.verdict)}}} by {latex_escape(verdict.method)} "
        rf"in {verdict.seconds:.2f}\,s.",
    ]
    if verdict.counterexample:
        point = ", ".join(rf"{sp.latex(sp.Symbol(k))} = {sp.latex(sp.Rational(v))}"
                          for k, v in verdict.counterexample.items())
        parts.append(rf"Counterexample (confirmed, $\dot V - W = {_latex_value(verdict.residual_value)}$): ${point}$.")
    if verdict.note:
        parts.append(rf"Note: {latex_escape(verdict.note)}")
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
    ]
    lines += _latex_premises(verdict, markdown=True)
    lines += [
        f"$$\\dot V = {sp.latex(verdict.lhs)}$$",
        "",
        f"$$W = {sp.latex(verdict.bound)}$$",
        "",
        f"$$\\dot V - W = {sp.latex(grouped_residual(verdict))}$$",
    ]
    smooth = _smooth_text(verdict)
    if smooth:
        lines += ["", *(f"- {line.strip()}" for line in smooth)]
    if verdict.counterexample:
        point = ", ".join(f"{k} = {v}" for k, v in verdict.counterexample.items())
        lines += ["", f"Counterexample (re-evaluated exactly, V' - W = {verdict.residual_value}): {point}"]
    if verdict.note:
        lines += ["", f"Note: {verdict.note}"]
    return "\n".join(lines) + "\n"
