"""The report as Markdown: tables, LaTeX formulas (``$$ ... $$``) and PNG figures beside it.

:func:`render_markdown` renders a results dictionary of :mod:`dzsym.pipeline`; the figures
are referenced as ``<figures>/<key>.png`` (written by :func:`dzsym.report.build.write_report`).
"""

from __future__ import annotations

from dzsym.mutate import STAGES, percent
from dzsym.pipeline import deploy_monitor_text
from dzsym.prove.certificates import summary_line as certificate_line

__all__ = ["figure_files", "render_markdown"]


def _cell(value) -> str:
    text = "-" if value is None else (f"{value:.4g}" if isinstance(value, float) else str(value))
    return text.replace("|", "\\|").replace("\n", " ")


def _table(headers, rows) -> list:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return lines + [""]


def figure_files(results: dict) -> dict:
    """``{file name: base64 PNG}`` of every figure in ``results`` (experiments and properties)."""
    files = {}
    sections = results["sections"]
    for run in sections.get("experiments", {}).get("runs", []):
        for key, data in run.get("figures", {}).items():
            files[f"{run['name']}_{key}.png"] = data
    for key, data in sections.get("properties", {}).get("figures", {}).items():
        files[f"{key}.png"] = data
    return files


def _verify(section, lines):
    lines += _table(["claim", "derivation", "verdict", "expected", "status", "method", "time"],
                    [[c["id"], c["derivation"], c["verdict"], c["expected"], f"**{c['status']}**", c["method"],
                      f"{c['seconds']:.2f} s"] for c in section["claims"]])
    for agreement in section.get("agreement", []):
        lines += [f"- {agreement['text']}: **{agreement['status']}**"]
    for row in section.get("design", []):
        lines += [f"- {row['case']}: hypothesis {row['text']}: **{row['status']}**"]
    lines += ["", "## Derivations", ""]
    for c in section["claims"]:
        lines += [f"### {c['id']} ({c['derivation']}): {c['verdict']}", "", c["statement"], "",
                  f"- expected: {c['expected']}; status: **{c['status']}**",
                  f"- method: {c['method']}; time: {c['seconds']:.2f} s",
                  f"- hypotheses: {', '.join(c.get('hypotheses') or []) or 'sign assumptions only'}", ""]
        for formula in c.get("formulas", []):
            name = {"V'": r"\dot V", "W": "W", "V' - W": r"\dot V - W"}.get(formula["name"], formula["name"])
            lines += [f"$${name} = {formula['latex']}$$", ""]
        if c.get("counterexample"):
            point = ", ".join(f"{k} = {v}" for k, v in c["counterexample"].items())
            lines += [f"Counterexample (re-evaluated exactly, V' - W = {c['residual_at_counterexample']}): {point}", ""]
        if c.get("note"):
            lines += [f"Note: {c['note']}", ""]
        if c.get("certificate"):
            lines += [f"Certificate: {certificate_line(c['certificate'])}", ""]
            uncertified = c["certificate"].get("uncertified", [])  # each region a certificate does not cover
            if uncertified:
                lines += [f"- {leaf['kind']} on `{leaf['conditions']}`: {leaf['reason']}" for leaf in uncertified] + [""]


def _weakest(section, lines):
    lines += _table(["study", "claim", "parameter", "weakest (proved)", "refuted at", "paper requires", "status"],
                    [[s["study"], s["claim"], s["parameter"], s["weakest"], s["refuted_below"], s["paper_condition"],
                      s["status"]] for s in section["studies"]])


def _generated(section, lines):
    if not section.get("root"):
        lines += [f"{', '.join(section['derivations'])}: {section.get('note', '')}", ""]
    elif section["status"] == "pass":
        lines += [f"`{section['root']}` matches a fresh generation of {', '.join(section['derivations'])}.", ""]
    else:
        lines += [f"`{section['root']}`: {section.get('note', '')}", ""] + [f"- `{s}`" for s in section["stale"]] + [""]


def _experiments(section, lines, folder):
    lines += ["Short horizons: the numbers show the loops run, not the papers' envelopes (docs/EXPERIMENTS.md).", ""]
    for run in section["runs"]:
        lines += [f"### {run['name']} ({run['t_final']:g} s): {run['status']}", ""]
        if run.get("error"):
            lines += [run["error"], ""]
        lines += _table(["quantity", "measured", "reported"],
                        [[k, v, run["reported"].get(k, "-")] for k, v in run["measured"].items()])
        lines += [f"![{run['name']} {key}]({folder}/{run['name']}_{key}.png)" for key in run.get("figures", {})]
        lines.append("")


def _properties(section, lines, folder):
    lines += [f"{section['draws']} random draws per law (hypothesis seed {section['seed']}).", ""]
    for law in section["laws"]:
        lines += [f"### {law['name']} ({law['t_final']:g} s, dt = {law['dt']:g}): {law['status']}", ""]
        if law.get("note"):
            lines += [law["note"], ""]
        rows = []
        for index, draw in enumerate(law["draws"], 1):
            values = ", ".join(f"{k}={v:.3g}" for k, v in {**draw["parameters"], **draw["initial_state"]}.items())
            checks = "; ".join(f"{k}: {r.get('outcome', 'holds' if r['holds'] else 'violated')} "
                               f"(margin {r.get('margin', float('nan')):.3g}, error {r.get('error', float('nan')):.2g})"
                               for k, r in draw["results"].items()) or draw.get("error", "")
            rows.append([index, values, checks, draw["status"]])
        lines += _table(["draw", "parameters and initial state", "properties", "status"], rows)
    lines += [f"![{key}]({folder}/{key}.png)" for key in section.get("figures", {})] + [""]


def _mutation(section, lines):
    stages = STAGES
    lines += [f"{section.get('note', '')}. Scores are of the mutants that change the loop; \"properties alone\" (along runs or "
              "at sampled states) is of those whose loop can run.", ""]
    lines += _table(["law", "mutants", "equivalent", "not applied", *stages, "any stage", "properties alone", "survivors"],
                    [[law["case"], law["mutants"], law["equivalent"], law.get("not_applied", 0),
                      *[percent(law["score"][s]) for s in stages],
                      percent(law["score"]["any"]), percent(law["properties_of_runnable"]),
                      ", ".join(law["survivors"]) or "none"] for law in section["laws"]])
    for law in section["laws"]:
        for outcome in law["outcomes"]:
            if outcome.get("not_applied"):
                lines.append(f"- {law['case']} {outcome['id']} not applied: {outcome['description']} "
                             f"({outcome['not_applied']})")
            elif outcome["equivalent"]:
                lines.append(f"- {law['case']} {outcome['id']} equivalent: {outcome['description']} "
                             f"({outcome['equivalent']})")
            if outcome["id"] in law["survivors"]:
                lines.append(f"- {law['case']} {outcome['id']}: {outcome['description']} "
                             f"({outcome['details'].get('harsh', '')})")
    lines.append("")


def _deploy(section, lines):
    lines += [f"{section.get('note', '')} (docs/DEPLOY.md).", ""]
    rows = []
    for law in section["laws"]:
        if "error" in law:
            rows.append([law["name"], law["error"], "", "", "", "", law["status"]])
            continue
        command = law["command"]
        verdicts = "; ".join(f"{k}: {v}" + ("" if law["float64"].get(k) == v else f" (float64: {law['float64'].get(k)})")
                             for k, v in law["float32"].items())
        rows.append([law["name"], f"{command['at_same_state']:.3g} ({command['digits_lost']:.1f} digits lost)", verdicts,
                     law["largest_period_text"], law["largest_period_delay_text"], deploy_monitor_text(law),
                     f"**{law['status']}**"])
    lines += _table(["law", "float32 command error", "properties in float32", "largest sample period",
                     "with one sample of delay", "runtime monitor", "status"], rows)
    lines.append("")


def render_markdown(results: dict, *, figures: str = "figures") -> str:
    """The report of a results dictionary as Markdown.

    Parameters
    ----------
    results : dict
        From :func:`dzsym.pipeline.run_checks`.
    figures : str
        The folder (relative to the Markdown file) the figures are written to.

    Returns
    -------
    str
    """
    sections = results["sections"]
    headline = (f"**{results['status']}** (exit code {results.get('exit_code')}) in "
                f"{results.get('seconds', 0):.1f} s, {results.get('created', '')}")
    lines = ["# dzsym check", "", headline, ""]
    if results.get("partial"):
        lines += ["**Partial results**: the check was interrupted; the sections it did not finish are marked "
                  "skipped.", ""]
    lines += _table(["section", "status", "time"],
                    [[name, f"**{s['status']}**", f"{s.get('seconds', 0):.1f} s"] for name, s in sections.items()])
    titles = {"verify": "Claims", "weakest": "Weakest conditions", "generated": "Generated code",
              "experiments": "Experiments (short horizon)", "properties": "Property checks",
              "mutation": "Mutation score", "deploy": "On a target: float32 and a sample period"}
    for name, section in sections.items():
        lines += [f"## {titles[name]}: {section['status']}", ""]
        if section["status"] == "skipped":
            lines += [section.get("note", "skipped"), ""]
        elif name in ("experiments", "properties"):
            {"experiments": _experiments, "properties": _properties}[name](section, lines, figures)
        else:
            {"verify": _verify, "weakest": _weakest, "generated": _generated, "mutation": _mutation,
             "deploy": _deploy}[name](
                section, lines)
    env = results.get("environment", {})
    lines += ["---", "", ", ".join(f"{k} {v}" for k, v in env.items()), ""]
    return "\n".join(lines)
