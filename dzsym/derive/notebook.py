"""How dzsym's objects show themselves in Jupyter: small, self-contained HTML and LaTeX.

The same content as the report, for one object: a derivation's V, rates, assumptions and claims
(LaTeX, as sympy itself shows in a notebook), a case's declaration, a verdict's outcome with its
formulas and counterexample. Formulas are the report's printers (:mod:`dzsym.derive.formulas`).
"""

from __future__ import annotations

from html import escape

import sympy as sp

from dzsym.derive.formulas import formula_latex, formula_mathml

__all__ = ["derivation_latex", "case_html", "verdict_html", "html_table"]


def html_table(header, rows) -> str:
    """A plain HTML table; cells are escaped unless given as ``("raw", html)``."""
    def cell(value):
        return value[1] if isinstance(value, tuple) and value[0] == "raw" else escape(str(value))

    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def derivation_latex(derivation) -> str:
    """``V``, each rate, each assumption and each claim of a derivation as one LaTeX ``aligned`` block."""
    lines = [rf"V &= {formula_latex(derivation.lyapunov)}"]
    for state, rate in derivation.dynamics.items():
        lines.append(rf"\dot{{{sp.latex(state)}}} &= {formula_latex(rate)}")
    for hypothesis in derivation.hypotheses:
        name = hypothesis.name.replace("_", r"\_")
        lines.append(rf"&{formula_latex(hypothesis.relation)} \quad \text{{({name})}}")
    for claim in derivation.claims:
        lhs = r"\dot V" if claim.lhs is None else formula_latex(claim.lhs)
        label = claim.id.replace("_", r"\_")
        lines.append(rf"\text{{{label}}}:\ {lhs} &\le {formula_latex(claim.bound)} \quad \text{{expected {claim.expect}}}")
    return "$$\\begin{aligned}" + r" \\ ".join(lines) + "\\end{aligned}$$"


def case_html(case) -> str:
    """A case's declaration: its claims, its loop, its properties, horizons and presets."""
    claims = [[d.name, c.id, c.expect, c.statement] for d, c in case.claims]
    parts = [f"<h4>{escape(case.name)}: {escape(case.title)}</h4>",
             f"<p>{escape(case.source)}{(' &middot; ' + escape(case.origin)) if case.origin else ''}</p>",
             html_table(["derivation", "claim", "expected", "statement"], claims)]
    if case.loop is not None:
        loop = case.loop
        parts.append(f"<p>closed loop: {len(loop.states)} states ({escape(', '.join(map(str, loop.states)))}), "
                     f"{len(loop.parameters)} parameters; claimed properties: "
                     f"{escape(', '.join(case.properties) or 'none')}"
                     f"{'; presets: ' + escape(', '.join(case.presets)) if case.presets else ''}</p>")
    return "<div>" + "".join(parts) + "</div>"


def verdict_html(verdict) -> str:
    """One claim's outcome: verdict, status, method, time, the formulas and any counterexample."""
    rows = [["claim", verdict.claim_id], ["derivation", verdict.derivation],
            ["verdict", f"{verdict.verdict} (expected {verdict.expected})"], ["status", verdict.status],
            ["method", verdict.method], ["time", f"{verdict.seconds:.2f} s"],
            ["V'", ("raw", formula_mathml(verdict.lhs))], ["W", ("raw", formula_mathml(verdict.bound))]]
    if verdict.counterexample:
        point = ", ".join(f"{k} = {v}" for k, v in verdict.counterexample.items())
        rows.append(["counterexample", f"{point} (V' - W = {verdict.residual_value}, re-evaluated exactly)"])
    if verdict.note:
        rows.append(["note", verdict.note])
    return f"<div>{html_table(['', ''], rows)}</div>"
