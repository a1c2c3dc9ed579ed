"""The pendulum written with sin directly (docs/examples/pendulum_energy.py: its energy as V, a tanh robust adaptive
law) through every stage, by the commands docs/TOUR.md shows for it, run as written; and the level sets of
an energy term ``c (1 - cos x1)``, which is not a square."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import sympy as sp

from dzsym.errors import ModelError
from dzsym.load import load_case
from dzsym.testing.properties import lyapunov_terms

DOCS = Path(__file__).resolve().parents[2] / "docs"
EXAMPLE = DOCS / "examples" / "pendulum_energy.py"


def _tour_commands() -> list:
    """The ``dzsym ... pendulum_energy.py`` lines of the tour's section on smooth functions."""
    section = (DOCS / "TOUR.md").read_text(encoding="utf-8").split("Smooth functions in proofs", 1)[1].split("\n## ", 1)[0]
    return [line.strip() for line in section.splitlines()
            if line.strip().startswith("dzsym ") and "pendulum_energy.py" in line]


@pytest.mark.solver
@pytest.mark.simulation
@pytest.mark.compiled
def test_pendulum_goes_through_every_stage(tmp_path):
    shutil.copy(EXAMPLE, tmp_path / "pendulum_energy.py")
    commands = _tour_commands()
    assert [c.split()[1] for c in commands] == ["verify", "generate", "simulate", "sweep", "check"]
    for command in commands:
        argv = [sys.executable, "-m", "dzsym.cli", *shlex.split(command)[1:]]
        result = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=600, check=False)
        assert result.returncode == 0, f"{command}\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
        if command.split()[1] == "simulate":
            assert re.search(r"\|x1\| <= [0-9.]+ \(in the well around x1 = 0\)", result.stdout)
    assert (tmp_path / "build" / "pendulum_energy" / "pendulum_energy.c").is_file()
    assert "tanh" in (tmp_path / "build" / "pendulum_energy" / "pendulum_energy.c").read_text()
    assert (tmp_path / "report" / "report.html").is_file()


@pytest.mark.solver
def test_pendulum_claim_rests_on_named_facts():
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "verify", str(EXAMPLE), "--json"],
                            capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr[-2000:]
    claims = {c["id"]: c for c in json.loads(result.stdout)["claims"]}
    assert claims["P1"]["verdict"] == "proved" and claims["P1-no-gain"]["verdict"] == "refuted"
    names = [f["name"] for f in claims["P1"]["facts"]]
    assert any(n.startswith("Polycarpou-Ioannou at tanh(x2/epsilon)") for n in names)
    assert any(n.startswith("sin range at sin(x1)") for n in names)  # V' holds sin x1 (the chain rule of 1 - cos)
    point = claims["P1-no-gain"]["counterexample"]
    assert not any(name.startswith("[") for name in point)  # the claim's variables, not the abstraction's


def test_energy_terms_of_V_are_read_with_their_lower_bound():
    loop = load_case(str(EXAMPLE)).loop
    terms = {t.label: t for t in lyapunov_terms(loop)}
    assert set(terms) == {"x1", "x2", "thetahat"}
    assert terms["x1"].core == 1 - sp.cos(sp.Symbol("x1", real=True)) and terms["x1"].base is None
    x1 = sp.Symbol("x1", real=True)
    cosine_alone = replace(loop, outputs={**loop.outputs, "V": loop.outputs["V"] + sp.cos(x1)})
    with pytest.raises(ModelError, match="neither a positive multiple of a square"):
        lyapunov_terms(cosine_alone)
