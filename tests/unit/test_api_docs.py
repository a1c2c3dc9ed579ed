"""The API reference builds from the numpydoc docstrings with warnings as errors (docs/api)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parents[2] / "docs" / "api"


def test_api_reference_builds_without_warnings(tmp_path):
    result = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                             str(DOCS), str(tmp_path / "html")], capture_output=True, text=True, timeout=300,
                            check=False)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    page = (tmp_path / "html" / "declare.html").read_text(encoding="utf-8")
    assert "dzsym.derive.case.Case" in page and "check_agreement" in page
