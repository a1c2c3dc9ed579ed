"""docs/TOUR.md walks a law that is not bundled through every stage: its code is the example file's,
and its commands run, exactly as written, from a folder holding only that file."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.solver, pytest.mark.simulation, pytest.mark.compiled]

DOCS = Path(__file__).resolve().parents[2] / "docs"
TOUR = (DOCS / "TOUR.md").read_text(encoding="utf-8")


def _commands() -> list:
    """The tour's ``$ dzsym ...`` lines, in order."""
    return [line.strip()[2:] for line in TOUR.splitlines() if line.strip().startswith("$ dzsym ")]


def test_tour_shows_the_example_file():
    shown = re.search(r"```python\n(.*?)```", TOUR, re.DOTALL).group(1)
    normalise = lambda text: [line for line in text.splitlines() if line.strip()]  # noqa: E731
    source = (DOCS / "examples" / "first_order.py").read_text(encoding="utf-8")
    assert "\n".join(normalise(shown)) in "\n".join(normalise(source))


def test_tour_commands_run_as_written(tmp_path):
    shutil.copy(DOCS / "examples" / "first_order.py", tmp_path / "first_order.py")
    commands = _commands()
    assert [c.split()[1] for c in commands] == ["verify", "generate", "simulate", "sweep", "check"]
    for command in commands:
        argv = [sys.executable, "-m", "dzsym.cli", *shlex.split(command)[1:]]
        result = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=600, check=False)
        assert result.returncode == 0, f"{command}\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
    assert (tmp_path / "build" / "first_order" / "first_order.c").is_file()
    assert (tmp_path / "first_order.png").stat().st_size > 1000
    assert (tmp_path / "report" / "report.html").is_file()


def test_the_verify_only_example_verifies():
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "verify", str(DOCS / "examples" / "my_law.py")],
                            capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "MY1-no-gain: counterexample (confirmed" in result.stdout
