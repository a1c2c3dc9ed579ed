"""Where a law fails: one offline HTML page of a sweep's results store (``dzsym report --sweep STORE``).

Per claimed property: the margin ``allowed - measured`` (negative: violated) against the dead
zone's parameters (``b_r`` against ``b_l``, ``m_r`` against ``m_l``, coloured by the margin, the
ten worst draws circled), the margin's histogram, and the ten worst draws with the
``dzsym simulate`` command that replays each. Blow-ups are listed with their time and signal.
The page has the main report's style (:data:`dzsym.report.html.STYLE`): no scripts, no network,
plots as base64 PNG.
"""

from __future__ import annotations

from html import escape
from pathlib import Path

import numpy as np
import pyarrow.compute as pc

from dzsym.experiments.common import figure
from dzsym.files import atomic_write_text
from dzsym.pipeline import figure_png
from dzsym.report.build import prepare_out
from dzsym.report.html import STYLE, _number, _pill, _table, _td
from dzsym.sweep.local import Draw
from dzsym.sweep.store import read_store

__all__ = ["SWEEP_PAGE", "WORST_SHOWN", "render_sweep_page", "replay_command", "sweep_status", "write_sweep_page"]

#: The page's file name inside the report folder.
SWEEP_PAGE = "sweep.html"
#: Worst draws listed (and circled) per property.
WORST_SHOWN = 10
#: Parameter pairs plotted against each other, when the draws set both.
PAIRS = (("b_l", "b_r"), ("m_l", "m_r"))


def replay_command(identity, row: dict) -> str:
    """The one-line ``dzsym simulate`` command that replays a stored row's draw."""
    draw = Draw(int(row["draw"]), {k: row[f"set_{k}"] for k in identity.parameters},
                {k: row[f"init_{k}"] for k in identity.initial_state})
    command = draw.replay(identity.target, identity.t_final)
    return command + (f" --preset {identity.preset!r}" if identity.preset else "")


def _column(table, name) -> np.ndarray:
    return table.column(name).to_numpy(zero_copy_only=False).astype(float)


def sweep_status(table, properties) -> str:
    """``FAIL`` when a draw violated a property or blew up, else ``pass`` (``skipped`` for no draws)."""
    if table.num_rows == 0:
        return "skipped"
    verdicts = set(table.column("verdict").to_pylist())
    return "FAIL" if verdicts - {"pass"} else "pass"


def _pairs(parameters) -> list:
    """The pairs plotted: :data:`PAIRS`, or per input channel of a multi-input law its break points
    (``b_l_j`` against ``b_r_j``) and each channel's slope against the next's (``m_r_1`` against ``m_r_2``)."""
    pairs = [(x, y) for x, y in PAIRS if x in parameters and y in parameters]
    j = 1
    while f"b_r_{j}" in parameters and f"b_l_{j}" in parameters:
        pairs.append((f"b_l_{j}", f"b_r_{j}"))
        if f"m_r_{j + 1}" in parameters:
            pairs.append((f"m_r_{j}", f"m_r_{j + 1}"))
        j += 1
    return pairs


def _scatter_figure(identity, table, margins, worst, name) -> str:
    pairs = _pairs(identity.parameters)
    fig, axes = figure(1, max(1, len(pairs)), figsize=(6.4 * max(1, len(pairs)), 4.6), squeeze=False)
    finite = np.isfinite(margins)
    for ax, (x, y) in zip(axes.flat, pairs):
        xs, ys = _column(table, f"set_{x}"), _column(table, f"set_{y}")
        points = ax.scatter(xs[finite], ys[finite], c=margins[finite], cmap="viridis", s=9, linewidths=0)
        ax.scatter(xs[worst], ys[worst], s=70, facecolors="none", edgecolors="#b42318", linewidths=1.4,
                   label=f"{len(worst)} worst")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.legend(loc="best", fontsize=8)
        fig.colorbar(points, ax=ax, label=f"{name} margin (allowed - measured)")
    for ax in list(axes.flat)[len(pairs):]:
        ax.set_axis_off()
    fig.suptitle(f"{name}: margin over the dead zone's parameters ({int(finite.sum())} draws)", fontsize=10)
    return figure_png(fig, dpi=80)


def _histogram_figure(margins, name) -> str:
    fig, axes = figure(1, 1, figsize=(5.2, 3.4), squeeze=False)
    ax = axes[0, 0]
    values = margins[np.isfinite(margins)]
    ax.hist(values, bins=min(60, max(5, int(np.sqrt(values.size)))), color="#2747a8")
    ax.axvline(0.0, color="#b42318", lw=1, ls="--", label="violated beyond 0")
    ax.set_xlabel(f"{name} margin (allowed - measured)")
    ax.set_ylabel("draws")
    ax.legend(loc="best", fontsize=8)
    return figure_png(fig, dpi=80)


def _img(data: str, caption: str) -> str:
    return (f'<figure><img alt="{escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{escape(caption)}</figcaption></figure>")


def _property_section(identity, table, name) -> str:
    margins = _column(table, f"margin_{name}")
    finite = np.isfinite(margins)
    if not finite.any():
        if (margins == np.inf).any():  # checked, with nothing to bound (no projected estimates for in_sets)
            return (f'<section id="property-{escape(name)}"><h2>{escape(name)} {_pill("pass")}</h2>'
                    f'<p class="note">{int((margins == np.inf).sum())} draws checked: nothing to bound on this '
                    "law, so no margin (infinite).</p></section>")
        return ""
    order = np.argsort(np.where(finite, margins, np.inf))
    worst = [int(i) for i in order[:WORST_SHOWN] if finite[i]]
    violated = int((margins[finite] < 0).sum())
    status = "FAIL" if violated else "pass"
    rows = []
    for rank, i in enumerate(worst, 1):
        row = table.slice(i, 1).to_pylist()[0]
        rows.append([_td(str(rank), num=True), _td(str(row["draw"]), num=True),
                     _td(_number(row[f"margin_{name}"]), raw=True, num=True),
                     _td(_number(row[f"measured_{name}"]), raw=True, num=True),
                     _td(_number(row[f"allowed_{name}"]), raw=True, num=True),
                     _td(_pill("pass" if row[f"holds_{name}"] else "FAIL"), raw=True),
                     _td(f'<code>{escape(replay_command(identity, row))}</code>', raw=True)])
    scatter = _img(_scatter_figure(identity, table, margins, worst, name),
                   f"{name}: margin against b_r, b_l and m_r, m_l; the {len(worst)} worst circled")
    histogram = _img(_histogram_figure(margins, name), f"{name}: histogram of the margin")
    return (f'<section id="property-{escape(name)}"><h2>{escape(name)} {_pill(status)}</h2>'
            f'<p class="note">{int(finite.sum())} draws checked, {violated} violated; worst margin '
            f"{_number(float(margins[finite].max()))}.</p>"
            f"{scatter}<div class=\"figures\">{histogram}</div>"
            f"<h3>The {len(worst)} worst draws</h3>"
            + _table(["#", "draw", "margin", "measured", "allowed", "holds", "replay"], rows, css="worst")
            + "</section>")


def _blow_ups(identity, table) -> str:
    rows = table.filter(pc.equal(table.column("verdict"), "blow-up")).to_pylist() if table.num_rows else []
    if not rows:
        return ""
    shown = [[_td(str(r["draw"]), num=True), _td(_number(r["blowup_time"]), raw=True, num=True),
              _td(r["blowup_signal"] or ""), _td(f'<code>{escape(replay_command(identity, r))}</code>', raw=True)]
             for r in rows[:WORST_SHOWN]]
    return (f'<section id="blow-ups"><h2>Blow-ups {_pill("FAIL")}</h2><p class="note">{len(rows)} draws blew up; '
            f"the first {len(shown)}:</p>" + _table(["draw", "time [s]", "signal", "replay"], shown) + "</section>")


def render_sweep_page(identity, table) -> str:
    """The page of a store's ``(identity, table)`` (:func:`dzsym.sweep.store.read_store`)."""
    status = sweep_status(table, identity.properties)
    sections = "".join(_property_section(identity, table, name) for name in identity.properties)
    wall = _column(table, "wall_seconds") if table.num_rows else np.array([0.0])
    cards = [("law", identity.law), ("draws stored", f"{table.num_rows} of {identity.samples}"),
             ("seed", str(identity.seed)), ("horizon", f"{identity.t_final:g} s, dt = {identity.dt:g}"),
             ("wall time per draw", f"{np.median(wall) * 1e3:.3g} ms (median)")]
    card_html = "".join(f'<div class="card {escape(status)}"><div class="label">{escape(k)}</div>'
                        f'<div class="value">{escape(v)}</div></div>' for k, v in cards)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>dzsym sweep: {escape(identity.law)} {escape(status)}</title>
<style>{STYLE}</style>
</head>
<body>
<header>
<span class="overall pill {escape(status)}">{escape(status)}</span>
<h1>dzsym sweep: {escape(identity.law)}</h1>
<div class="meta">Where the claimed properties hold and where they fail over random dead zones &middot;
source hash {escape(identity.source_hash[:12])} &middot; dzsym {escape(identity.dzsym_version)}
{("&middot; preset " + escape(identity.preset)) if identity.preset else ""}</div>
</header>
<main>
<div class="cards">{card_html}</div>
{sections or '<p class="note">No draw was checked yet.</p>'}
{_blow_ups(identity, table)}
<footer>margin = allowed - measured: negative means violated. Replay a draw with its command.</footer>
</main>
</body>
</html>
"""


def write_sweep_page(store, out) -> tuple:
    """Write ``out/sweep.html`` of the store folder ``store``; ``(path, status)``."""
    identity, table = read_store(store)
    folder = prepare_out(out)
    page = render_sweep_page(identity, table)
    path = atomic_write_text(Path(folder) / SWEEP_PAGE, page)
    return path, sweep_status(table, identity.properties)
