"""Writing a report folder: ``report.html``, ``report.md``, ``results.json`` and ``figures/*.png``."""

from __future__ import annotations

import base64
import json
from pathlib import Path

from dzsym.errors import ResultsError
from dzsym.report.html import render_html
from dzsym.report.markdown import figure_files, render_markdown

__all__ = ["read_results", "write_report"]


def write_report(results: dict, out) -> dict:
    """Write the report of ``results`` into the folder ``out`` (created when missing).

    Parameters
    ----------
    results : dict
        From :func:`dzsym.pipeline.run_checks` (or read back by :func:`read_results`).
    out : path

    Returns
    -------
    dict
        ``{"html": Path, "markdown": Path, "json": Path, "figures": [Path, ...]}``.
    """
    out = Path(out)
    figures_dir = out / "figures"
    figures_dir.mkdir(parents=True, exist_ok=True)
    figures = []
    for name, data in figure_files(results).items():
        path = figures_dir / name
        path.write_bytes(base64.b64decode(data))
        figures.append(path)
    html_path, md_path, json_path = out / "report.html", out / "report.md", out / "results.json"
    html_path.write_text(render_html(results), encoding="utf-8")
    md_path.write_text(render_markdown(results, figures="figures"), encoding="utf-8")
    json_path.write_text(json.dumps(results, indent=1), encoding="utf-8")
    return {"html": html_path, "markdown": md_path, "json": json_path, "figures": figures}


def read_results(path) -> dict:
    """A results dictionary read back from ``results.json``."""
    path = Path(path)
    if not path.is_file():
        raise ResultsError(f"results file {str(path)!r} does not exist; run `dzsym check --out DIR` to write one")
    try:
        results = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ResultsError(f"results file {str(path)!r} is not JSON: {error}") from None
    if not isinstance(results, dict) or results.get("schema") != 1 or "sections" not in results:
        raise ResultsError(f"results file {str(path)!r} was not written by `dzsym check` (schema 1)")
    return results
