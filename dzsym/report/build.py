"""Writing a report folder: ``report.html``, ``report.md``, ``results.json`` and ``figures/*.png``."""

from __future__ import annotations

import base64
import json
import os
from pathlib import Path

from dzsym.errors import ResultsError
from dzsym.files import atomic_write_bytes, atomic_write_text, deferred_interrupt, inside
from dzsym.report.html import render_html
from dzsym.report.markdown import figure_files, render_markdown

__all__ = ["prepare_out", "read_results", "write_partial_results", "write_report"]


#: The list of files the last report wrote into its folder: what the next one may replace or remove.
WRITTEN_LIST = ".dzsym-report-files.json"


def prepare_out(out) -> Path:
    """The report folder, made (if missing) and probed for writing before any work: an error names it."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ResultsError(f"--out {str(out)!r} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".dzsym-probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise ResultsError(f"--out {str(out)!r} cannot be written: {error.strerror or error}") from None
    return out


def _rendered(results: dict) -> dict:
    """Every file of the report as bytes, rendered in memory (a results dict of the wrong shape is a ResultsError)."""
    try:
        files = {f"figures/{name}": base64.b64decode(data) for name, data in figure_files(results).items()}
        files["report.html"] = render_html(results).encode("utf-8")
        files["report.md"] = render_markdown(results, figures="figures").encode("utf-8")
    except (KeyError, TypeError, ValueError, AttributeError) as error:
        raise ResultsError(f"the results have the wrong shape ({type(error).__name__}: {error}); they were not "
                           "written by this version of `dzsym check`") from None
    files["results.json"] = json.dumps(results, indent=1).encode("utf-8")
    return files


def write_report(results: dict, out) -> dict:
    """Write the report of ``results`` into the folder ``out`` (created when missing), losing nothing.

    Every file is rendered first, then each is written atomically (:func:`dzsym.files.atomic_write_bytes`);
    figures the previous report wrote and this one does not are removed; other files are left alone.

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
    out = prepare_out(out)
    files = _rendered(results)
    try:
        before = json.loads((out / WRITTEN_LIST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        before = []
    # The names to write (figure names come from the results) and to remove (from the list the last
    # report left in the folder) are input: each is checked to stay inside ``out`` before anything is
    # written or removed.
    writes = {inside(out, name, source="the results' figure names"): data for name, data in files.items()}
    listed = f"the list of written files {str(out / WRITTEN_LIST)!r}"
    stale = [inside(out, name, source=listed) for name in set(before if isinstance(before, list) else []) - set(files)
             if isinstance(name, str) and name.startswith("figures/")]
    with deferred_interrupt():
        (out / "figures").mkdir(exist_ok=True)
        for path, data in writes.items():
            atomic_write_bytes(path, data)
        for path in stale:
            path.unlink(missing_ok=True)
        atomic_write_text(out / WRITTEN_LIST, json.dumps(sorted(files)))
    return {"html": out / "report.html", "markdown": out / "report.md", "json": out / "results.json",
            "figures": [out / name for name in files if name.startswith("figures/")]}


def write_partial_results(results: dict, out) -> Path:
    """Write only ``results.json`` (atomically): the sections finished so far of a running check."""
    return atomic_write_text(Path(out) / "results.json", json.dumps(results, indent=1))


def read_results(path) -> dict:
    """A results dictionary read back from ``results.json``."""
    path = Path(path)
    if not path.is_file():
        raise ResultsError(f"results file {str(path)!r} does not exist; run `dzsym check --out DIR` to write one")
    try:
        results = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ResultsError(f"results file {str(path)!r} is not JSON: {error}") from None
    if not isinstance(results, dict) or results.get("schema") != 1 or not isinstance(results.get("sections"), dict):
        raise ResultsError(f"results file {str(path)!r} was not written by `dzsym check` (schema 1)")
    bad = [name for name, section in results["sections"].items()
           if not isinstance(section, dict) or section.get("status") not in ("pass", "FAIL", "unknown", "skipped")]
    if bad or "status" not in results:
        raise ResultsError(f"results file {str(path)!r} has sections of the wrong shape: {bad or 'status'}")
    return results
