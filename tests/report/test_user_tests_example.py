"""docs/examples/test_first_order.py, the example of a user's own property tests, runs and passes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.property, pytest.mark.simulation]

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "test_first_order.py"


def test_the_users_test_file_passes(tmp_path):
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(EXAMPLE)],
                            cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stdout[-3000:]
    assert "2 passed" in result.stdout
