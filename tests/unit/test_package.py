"""The package's public face: a curated __all__ and an import that does no heavy work."""

from __future__ import annotations

import json
import subprocess
import sys

import dzsym


def test_import_pulls_in_no_heavy_backend():
    code = "import sys, json, dzsym; print(json.dumps(sorted(m for m in ('z3', 'casadi', 'control', 'matplotlib', 'scipy', 'sympy') if m in sys.modules)))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(result.stdout) == []


def test_public_names_exist():
    for name in dzsym.__all__:
        assert hasattr(dzsym, name), name
    assert issubclass(dzsym.ModelError, ValueError) and issubclass(dzsym.ModelError, dzsym.DzsymError)
