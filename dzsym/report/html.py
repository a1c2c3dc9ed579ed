"""The report as one self-contained HTML page: no scripts, no fonts, no network.

Formulas are presentation MathML (browsers render it natively), plots are base64 PNG ``<img>``
elements, the style sheet is inline. :func:`render_html` renders a results dictionary of
:mod:`dzsym.pipeline` and nothing else, so ``results.json`` is enough to rebuild the page.
"""

from __future__ import annotations

from html import escape

from dzsym.mutate import STAGES, percent
from dzsym.pipeline import deploy_monitor_text, section_summary
from dzsym.prove.certificates import summary_line as certificate_line

__all__ = ["STYLE", "render_html"]

#: The page's style sheet (inline, so the file is self-contained).
STYLE = """
:root { --fg: #1d2433; --muted: #5b6478; --line: #dfe3ea; --bg: #f6f7fa; --card: #ffffff;
        --pass: #17803d; --pass-bg: #e3f5e9; --fail: #b42318; --fail-bg: #fde8e6;
        --unknown: #9a5b00; --unknown-bg: #fff2d6; --skipped: #5b6478; --skipped-bg: #eceff3;
        --accent: #2747a8; }
* { box-sizing: border-box; }
body { margin: 0; font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       color: var(--fg); background: var(--bg); }
header { background: #18213a; color: #fff; padding: 22px 32px 18px; }
header h1 { margin: 0 0 4px; font-size: 24px; font-weight: 650; letter-spacing: .2px; }
header .meta { color: #c4cbe0; font-size: 13px; }
header .overall { float: right; font-size: 18px; padding: 6px 16px; border-radius: 999px; font-weight: 700; }
main { max-width: 1180px; margin: 0 auto; padding: 20px 32px 48px; }
h2 { font-size: 19px; margin: 34px 0 10px; padding-bottom: 4px; border-bottom: 2px solid var(--line); }
h3 { font-size: 16px; margin: 0 0 6px; }
.cards { display: grid; grid-template-columns: repeat(auto-fit, minmax(200px, 1fr)); gap: 12px; }
.card { background: var(--card); border: 1px solid var(--line); border-radius: 10px; padding: 12px 14px; }
.card .label { color: var(--muted); font-size: 12px; text-transform: uppercase; letter-spacing: .6px; }
.card .value { font-size: 17px; font-weight: 600; margin-top: 2px; }
.card.pass { border-left: 5px solid var(--pass); } .card.FAIL { border-left: 5px solid var(--fail); }
.card.unknown { border-left: 5px solid var(--unknown); } .card.skipped { border-left: 5px solid var(--skipped); }
table { border-collapse: collapse; width: 100%; background: var(--card); border: 1px solid var(--line);
        border-radius: 8px; overflow: hidden; font-size: 14px; }
th, td { text-align: left; padding: 6px 10px; border-bottom: 1px solid var(--line); vertical-align: top; }
th { background: #eef1f6; font-weight: 600; font-size: 13px; color: #39415a; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr:last-child td { border-bottom: none; }
.pill { display: inline-block; padding: 1px 10px; border-radius: 999px; font-size: 12.5px; font-weight: 700; }
.pill.pass { color: var(--pass); background: var(--pass-bg); }
.pill.FAIL { color: var(--fail); background: var(--fail-bg); }
.pill.unknown { color: var(--unknown); background: var(--unknown-bg); }
.pill.skipped { color: var(--skipped); background: var(--skipped-bg); }
.claim { background: var(--card); border: 1px solid var(--line); border-radius: 10px; padding: 14px 16px;
         margin: 12px 0; }
.claim .statement { color: var(--muted); margin: 0 0 8px; }
.formula { display: grid; grid-template-columns: 70px 1fr; align-items: center; gap: 8px; margin: 6px 0; }
.formula .name { font-weight: 600; color: var(--accent); }
.formula .body { overflow-x: auto; padding: 6px 10px; background: #fafbfd; border: 1px solid var(--line);
                 border-radius: 6px; }
math { font-size: 1.05em; }
.counterexample { margin-top: 8px; }
.counterexample table { width: auto; font-size: 13px; }
code, .mono { font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size: 13px; }
.note { color: var(--muted); font-size: 13.5px; }
.figures { display: grid; grid-template-columns: repeat(auto-fit, minmax(420px, 1fr)); gap: 12px; margin-top: 12px; }
figure { margin: 0; background: var(--card); border: 1px solid var(--line); border-radius: 8px; padding: 8px; }
figure img { width: 100%; height: auto; display: block; }
figcaption { color: var(--muted); font-size: 12.5px; margin-top: 4px; }
details summary { cursor: pointer; color: var(--accent); font-size: 13.5px; }
footer { color: var(--muted); font-size: 12.5px; margin-top: 40px; }
"""

_TITLES = {
    "verify": "Claims",
    "weakest": "Weakest conditions",
    "generated": "Generated code",
    "experiments": "Experiments (short horizon)",
    "properties": "Property checks",
    "mutation": "Mutation score",
    "deploy": "On a target: float32 and a sample period",
}


def _pill(status: str) -> str:
    return f'<span class="pill {escape(status)}">{escape(status)}</span>'


def _number(value, digits=4) -> str:
    if value is None:
        return "&ndash;"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        return escape(f"{value:.{digits}g}")
    return escape(str(value))


def _table(headers, rows, *, css="") -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(cells) + "</tr>" for cells in rows)
    klass = f' class="{css}"' if css else ""
    return f"<table{klass}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _td(text, *, raw=False, num=False) -> str:
    content = text if raw else escape(str(text))
    return f'<td class="num">{content}</td>' if num else f"<td>{content}</td>"


def _cards(sections) -> str:
    cards = []
    for name, section in sections.items():
        status = section["status"]
        cards.append(
            f'<div class="card {escape(status)}"><div class="label">{escape(_TITLES[name])}</div>'
            f'<div class="value">{escape(section_summary(name, section))}</div>'
            f'<div>{_pill(status)} <span class="note">{section.get("seconds", 0):.1f} s</span></div></div>'
        )
    return f'<div class="cards">{"".join(cards)}</div>'


def _verdict_table(claims) -> str:
    rows = []
    for c in claims:
        rows.append([
            _td(f'<a href="#claim-{escape(c["id"])}">{escape(c["id"])}</a>', raw=True), _td(c["derivation"]),
            _td(c["verdict"]), _td(c["expected"]), _td(_pill(c["status"]), raw=True), _td(c["method"]),
            _td(f'{c["seconds"]:.2f} s', num=True),
        ])
    return _table(["claim", "derivation", "verdict", "expected", "status", "method", "time"], rows,
                  css="verdicts")


def _counterexample(claim) -> str:
    point = claim.get("counterexample")
    if not point:
        return ""
    rows = [[_td(name, raw=False), _td(value, num=True)] for name, value in point.items()]
    return (f'<div class="counterexample"><strong>Counterexample</strong> '
            f'<span class="note">(re-evaluated exactly: every hypothesis holds and V&prime; &minus; W = '
            f'{escape(str(claim.get("residual_at_counterexample")))} &gt; 0)</span>'
            f'<details><summary>{len(point)} values</summary>{_table(["symbol", "value"], rows)}</details></div>')


def _regions(claim) -> str:
    regions = claim.get("region_list") or []
    if not regions:
        return ""
    rows = [[_td(r["conditions"]), _td(r["verdict"]), _td(r["method"]), _td(f'{r["seconds"]:.3f} s', num=True)]
            for r in regions]
    return (f"<details><summary>nonsmooth case split: {len(regions)} regions</summary>"
            f'{_table(["region", "verdict", "method", "time"], rows)}</details>')


def _claim_card(claim) -> str:
    formulas = "".join(
        f'<div class="formula"><div class="name">{escape(f["name"])}</div><div class="body">{f["mathml"]}</div></div>'
        for f in claim.get("formulas", [])
    )
    hypotheses = ", ".join(claim.get("hypotheses") or []) or "sign assumptions only"
    note = f'<p class="note">Note: {escape(claim["note"])}</p>' if claim.get("note") else ""
    if claim.get("certificate"):
        note += f'<p class="note">Certificate: {escape(certificate_line(claim["certificate"]))}</p>'
        note += "".join(f'<p class="note">{escape(leaf["kind"])} on {escape(leaf["conditions"])}: '
                        f'{escape(leaf["reason"])}</p>' for leaf in claim["certificate"].get("uncertified", []))

    return (
        f'<div class="claim" id="claim-{escape(claim["id"])}">'
        f'<h3>{escape(claim["id"])} <span class="note">({escape(claim["derivation"])})</span> {_pill(claim["status"])}</h3>'
        f'<p class="statement">{escape(claim["statement"])}</p>'
        f'<p class="note">Verdict <strong>{escape(claim["verdict"])}</strong> (expected {escape(claim["expected"])}) '
        f'by {escape(claim["method"])} in {claim["seconds"]:.2f} s. Hypotheses: {escape(hypotheses)}.</p>'
        f"{formulas}{_counterexample(claim)}{_regions(claim)}{note}</div>"
    )


def _agreement(section) -> str:
    rows = [[_td(a["derivation"]), _td(_number(a["worst"]), raw=True, num=True), _td(a["state"]),
             _td(str(a["points"]), raw=True, num=True), _td(_pill(a["status"]), raw=True)]
            for a in section.get("agreement", [])]
    design = [[_td(d["case"]), _td(d["hypothesis"]), _td(d["relation"]),
               _td(", ".join(f"{k} = {v:.4g}" for k, v in sorted(d["values"].items()))), _td(_pill(d["status"]), raw=True)]
              for d in section.get("design", [])]
    out = ""
    if rows:
        out += ('<p class="note">Each proved derivation against the closed loop that is generated and simulated: '
                "its rates, and its V, against the loop's at random points (largest relative gap).</p>"
                + _table(["derivation", "largest gap", "in", "points", "status"], rows))
    if design:
        out += ('<p class="note">The claims\' hypotheses at the loop\'s design values (those that depend on no '
                "state or signal): a design value that breaks one is outside what was proved.</p>"
                + _table(["law", "hypothesis", "relation", "values", "status"], design))
    return out


def _verify(section) -> str:
    claims = section["claims"]
    cards = "".join(_claim_card(c) for c in claims)
    return (f"{_verdict_table(claims)}{_agreement(section)}<h2>Derivations</h2>"
            '<p class="note">For each claim: V&prime; along the closed loop, the claimed bound W and the residual '
            "V&prime; &minus; W (collected by its nonsmooth atoms); the claim holds where the residual is &le; 0.</p>"
            f"{cards}")


def _weakest(section) -> str:
    rows = []
    for s in section["studies"]:
        ratio = f'{s["paper_over_weakest"]:.3g}&times;' if s.get("paper_over_weakest") else "weakest &le; 0"
        rows.append([_td(s["study"]), _td(s["claim"]), _td(s["parameter"], raw=False),
                     _td(_number(s["weakest"]), raw=True, num=True), _td(_number(s["refuted_below"]), raw=True, num=True),
                     _td(_number(s["paper_condition"]), raw=True, num=True), _td(ratio, raw=True, num=True),
                     _td(_pill(s["status"]), raw=True)])
    return ('<p class="note">Bisection on one design parameter, each step a full proof or a confirmed refutation: '
            "the claim is proved at &ldquo;weakest&rdquo; and refuted just below it.</p>"
            + _table(["study", "claim", "parameter", "weakest (proved)", "refuted at", "paper requires",
                      "paper / weakest", "status"], rows))


def _generated(section) -> str:
    names = ", ".join(section.get("derivations", []))
    if not section.get("root"):
        return f'<p>{_pill(section["status"])} {escape(names)}: {escape(section.get("note", ""))}</p>'
    if section["status"] == "pass":
        return f'<p>{_pill("pass")} <code>{escape(section["root"])}</code> matches a fresh generation of {escape(names)}.</p>'
    items = "".join(f"<li><code>{escape(entry)}</code></li>" for entry in section.get("stale", []))
    return (f'<p>{_pill(section["status"])} <code>{escape(section["root"])}</code>: '
            f'{escape(section.get("note", ""))}</p><ul>{items}</ul>')


def _figures(figures: dict, captions: dict | None = None) -> str:
    items = []
    for key, data in figures.items():
        caption = (captions or {}).get(key, key)
        items.append(f'<figure><img alt="{escape(caption)}" src="data:image/png;base64,{data}">'
                     f"<figcaption>{escape(caption)}</figcaption></figure>")
    return f'<div class="figures">{"".join(items)}</div>'


def _experiments(section) -> str:
    intro = ('<p class="note">Each paper\'s experiments on a short horizon (the papers\' are 50 s and 12 s, see '
             "docs/EXPERIMENTS.md): the numbers show the loop runs, not the papers' envelopes. &ldquo;Reported&rdquo; "
             "values are read from the papers' text and axis limits.</p>")
    parts = [intro]
    for run in section["runs"]:
        parts.append(f'<h3>{escape(run["name"])} <span class="note">({run["t_final"]:g} s)</span> {_pill(run["status"])}</h3>')
        if run.get("error"):
            parts.append(f'<p class="note">{escape(run["error"])}</p>')
        rows = [[_td(key), _td(_number(value), raw=True, num=True), _td(run["reported"].get(key, "-"))]
                for key, value in run["measured"].items()]
        if rows:
            parts.append(_table(["quantity", "measured", "reported"], rows))
        parts.append(_figures(run.get("figures", {}), {k: f'{run["name"]} {k}' for k in run.get("figures", {})}))
    return "".join(parts)


def _properties(section) -> str:
    intro = (f'<p class="note">{section["draws"]} random draws per law (dead zone inside the example\'s bounds, '
             f'initial states in a box, estimates in their sets; hypothesis seed {section["seed"]}), checked '
             "as <code>dzsym.testing.properties</code> derives them from each law's claim, with a tolerance of 4x "
             "each run's numerical-error estimate (the draw rerun at a tenth of the adaptive tolerances).</p>")
    parts = [intro]
    for law in section["laws"]:
        parts.append(f'<h3>{escape(law["name"])} <span class="note">({law["t_final"]:g} s, dt = {law["dt"]:g})</span> '
                     f'{_pill(law["status"])}</h3>')
        if law.get("note"):
            parts.append(f'<p class="note">{escape(law["note"])}</p>')
        rows = []
        for index, draw in enumerate(law["draws"], 1):
            values = {**draw["parameters"], **draw["initial_state"]}
            shown = ", ".join(f"{k}={v:.3g}" for k, v in values.items())
            checks = "; ".join(
                f'{k}: {r.get("outcome", "holds" if r["holds"] else "violated")} (margin {r.get("margin", float("nan")):.3g}, '
                f'error {r.get("error", float("nan")):.2g})'
                for k, r in draw["results"].items()) or escape(draw.get("error", ""))
            rows.append([_td(str(index), num=True), _td(f'<span class="mono">{escape(shown)}</span>', raw=True),
                         _td(checks, raw=True), _td(_pill(draw["status"]), raw=True)])
        parts.append(_table(["draw", "parameters and initial state", "properties", "status"], rows))
    parts.append(_figures(section.get("figures", {}), {"properties_V": "V(t) along each draw (log scale)"}))
    return "".join(parts)


def _mutation(section) -> str:
    parts = [f'<p class="note">{escape(section.get("note", ""))}. Scores are of the mutants that change the loop; '
             "&ldquo;properties alone&rdquo; (along runs or at sampled states) is of those whose loop can run.</p>"]
    stages = STAGES
    rows = []
    for law in section["laws"]:
        score = law["score"]
        rows.append([_td(law["case"]), _td(str(law["mutants"]), num=True), _td(str(law["equivalent"]), num=True),
                     _td(str(law.get("not_applied", 0)), num=True),
                     *[_td(percent(score[s]), raw=True, num=True) for s in stages],
                     _td(percent(score["any"]), raw=True, num=True),
                     _td(percent(law["properties_of_runnable"]), raw=True, num=True),
                     _td(", ".join(law["survivors"]) or "none"), _td(_pill(law["status"]), raw=True)])
    parts.append(_table(["law", "mutants", "equivalent", "not applied", *stages, "any stage", "properties alone",
                         "survivors", "status"], rows))
    for law in section["laws"]:
        unscored = [(o, "not applied", o["not_applied"]) if o.get("not_applied") else (o, "equivalent", o["equivalent"])
                    for o in law["outcomes"] if o.get("not_applied") or o["equivalent"]]
        if unscored:
            items = "".join(f'<li><b>{escape(o["id"])}</b> {kind}: {escape(o["description"])} '
                            f'<span class="note">({escape(why)})</span></li>' for o, kind, why in unscored)
            parts.append(f'<h3>{escape(law["case"])}: not scored</h3><ul>{items}</ul>')
        survivors = [o for o in law["outcomes"] if o["id"] in law["survivors"]]
        if survivors:
            items = "".join(f'<li><b>{escape(o["id"])}</b>: {escape(o["description"])} '
                            f'<span class="note">({escape(o["details"].get("harsh", ""))})</span></li>' for o in survivors)
            parts.append(f'<h3>{escape(law["case"])}: survivors</h3><ul>{items}</ul>')
    return "".join(parts)


def _deploy(section) -> str:
    parts = [f'<p class="note">{escape(section.get("note", ""))} (docs/DEPLOY.md).</p>']
    rows = []
    for law in section["laws"]:
        if "error" in law:
            rows.append([_td(law["name"]), _td(law["error"]), _td(""), _td(""), _td(""), _td(""),
                         _td(_pill(law["status"]), raw=True)])
            continue
        command = law["command"]
        verdicts = "; ".join(f"{k}: {v}" + ("" if law["float64"].get(k) == v else f" (float64: {law['float64'].get(k)})")
                             for k, v in law["float32"].items())
        rows.append([_td(law["name"]), _td(f"{command['at_same_state']:.3g} ({command['digits_lost']:.1f} digits lost)"),
                     _td(verdicts), _td(law["largest_period_text"]), _td(law["largest_period_delay_text"]),
                     _td(deploy_monitor_text(law)), _td(_pill(law["status"]), raw=True)])
    parts.append(_table(["law", "float32 command error", "properties in float32", "largest sample period",
                         "with one sample of delay", "runtime monitor", "status"], rows))
    return "".join(parts)


_RENDER = {"verify": _verify, "weakest": _weakest, "generated": _generated, "experiments": _experiments,
           "properties": _properties, "mutation": _mutation, "deploy": _deploy}


def render_html(results: dict) -> str:
    """The report page of a results dictionary (:func:`dzsym.pipeline.run_checks`).

    Parameters
    ----------
    results : dict

    Returns
    -------
    str
        A complete HTML5 document with inline style, MathML formulas and base64 PNG figures.
    """
    sections = results["sections"]
    env = results.get("environment", {})
    body = []
    for name, section in sections.items():
        anchor = "verdicts" if name == "verify" else name
        body.append(f'<section id="{anchor}"><h2>{escape(_TITLES[name])} {_pill(section["status"])}</h2>')
        if section["status"] == "skipped":
            body.append(f'<p class="note">{escape(section.get("note", "skipped"))}</p>')
        else:
            body.append(_RENDER[name](section))
        body.append("</section>")
    versions = ", ".join(f"{k} {v}" for k, v in env.items() if k != "platform")
    status = results["status"]
    if results.get("partial"):
        body.insert(0, '<p class="note"><strong>Partial results</strong>: the check was interrupted; the '
                    "sections it did not finish are marked skipped.</p>")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>dzsym check: {escape(status)}</title>
<style>{STYLE}</style>
</head>
<body>
<header>
<span class="overall pill {escape(status)}">{escape(status)}</span>
<h1>dzsym check</h1>
<div class="meta">Lyapunov claims, generated code, experiments and closed-loop properties &middot;
{escape(results.get("created", ""))} &middot; {results.get("seconds", 0):.1f} s &middot; exit code {results.get("exit_code")}</div>
</header>
<main>
{_cards(sections)}
{"".join(body)}
<footer>{escape(versions)} &middot; {escape(env.get("platform", ""))}</footer>
</main>
</body>
</html>
"""
