"""``dzsym check`` end to end: every section runs, passes, and the report is written (about 1.5 min)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.solver, pytest.mark.simulation]


def test_dzsym_check_passes_and_writes_the_report(tmp_path):
    out = tmp_path / "report"
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "check", "--out", str(out), "--json"],
                            capture_output=True, text=True, timeout=600, check=False)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads(result.stdout)
    assert {name: s["status"] for name, s in summary["sections"].items()} == {
        "verify": "pass", "weakest": "pass", "generated": "pass", "experiments": "pass", "properties": "pass",
        "mutation": "skipped", "deploy": "skipped"}  # minutes: only with --mutate, --deploy
    claims = len(summary["sections"]["verify"]["claims"])
    assert f"[verify {claims}/{claims}]" in result.stderr  # progress lines (stderr is not a terminal)
    assert summary["seconds"] < 300
    assert {p.name for p in out.iterdir()} >= {"report.html", "report.md", "results.json", "figures"}
    assert len(list((out / "figures").glob("*.png"))) >= 13
