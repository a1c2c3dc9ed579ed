"""docs/TOUR.md's example derivation: `dzsym verify docs/examples/my_law.py` proves MY1 and refutes MY1-no-gain."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.solver

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "my_law.py"


def test_tour_example_verifies():
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "verify", str(EXAMPLE), "--json"],
                            capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr[-3000:]
    claims = {c["id"]: c for c in json.loads(result.stdout)["claims"]}
    assert claims["MY1"]["verdict"] == "proved" and claims["MY1"]["status"] == "pass"
    assert claims["MY1-no-gain"]["verdict"] == "refuted" and claims["MY1-no-gain"]["counterexample"]
    assert claims["MY1-no-gain"]["status"] == "pass"


def test_tour_shows_the_example_file():
    import re

    tour = (EXAMPLE.parents[1] / "TOUR.md").read_text(encoding="utf-8")
    shown = re.search(r"```python\n(.*?)```", tour, re.DOTALL).group(1)
    normalise = lambda text: [line for line in text.splitlines() if line.strip()]
    assert "\n".join(normalise(shown)) in "\n".join(normalise(EXAMPLE.read_text(encoding="utf-8")))
