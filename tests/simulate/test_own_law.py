"""A law that is not bundled, through every stage from its file alone, as a user runs it (docs/TOUR.md).

``first_order.py`` is a class-A law written once with the builders; ``direct_law.py`` writes its
derivation and closed loop by hand (a state-dependent input gain), checked for agreement on load.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dzsym.cli import main

pytestmark = [pytest.mark.solver, pytest.mark.simulation, pytest.mark.compiled]

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"


@pytest.mark.parametrize("law", ["first_order.py", "direct_law.py"])
def test_every_stage_from_the_file(law, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = str(EXAMPLES / law)
    name = Path(law).stem

    assert main(["verify", path, "--json"]) == 0
    claims = json.loads(capsys.readouterr().out)["claims"]
    assert claims and all(c["status"] == "pass" for c in claims)
    assert any(c["verdict"] == "proved" for c in claims)

    assert main(["generate", "--output", "gen", path]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in (tmp_path / "gen" / name).iterdir()) == sorted(
        [f"{name}.c", f"{name}.h", f"{name}.casadi", "manifest.json"])
    assert main(["generate", "--check", "--output", "gen", path]) == 0
    capsys.readouterr()

    assert main(["simulate", path, "--t-final", "2", "--plot", "run.png", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["properties"]["lyapunov"]["holds"] and (tmp_path / "run.png").stat().st_size > 1000

    assert main(["sweep", path, "--samples", "3", "--t-final", "0.5", "--json"]) == 0
    worst = json.loads(capsys.readouterr().out)["worst"]
    assert set(worst) == {"bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate"}
    assert all(w["source"] and w["error"] is not None for k, w in worst.items() if k != "in_sets")
    assert all(w["replay"].startswith(f"dzsym simulate {path} --set b_r=") for w in worst.values())

    assert main(["check", path, "--out", "report", "--json"]) == 0
    sections = json.loads(capsys.readouterr().out)["sections"]
    assert sections["verify"]["status"] == "pass" and sections["verify"]["agreement"][0]["status"] == "pass"
    assert sections["generated"]["status"] == "pass" and "compiled" in sections["generated"]["note"]
    assert sections["properties"]["status"] == "pass"
    assert (tmp_path / "report" / "report.html").is_file()


def test_a_sweep_draw_replays_with_simulate(capsys):
    path = str(EXAMPLES / "first_order.py")
    assert main(["sweep", path, "--samples", "2", "--t-final", "0.5", "--json"]) == 0
    worst = json.loads(capsys.readouterr().out)["worst"]["lyapunov"]
    argv = worst["replay"].split()[1:] + ["--json"]
    assert main(argv) == 0
    replayed = json.loads(capsys.readouterr().out)["properties"]["lyapunov"]
    assert replayed["measured"] == pytest.approx(worst["measured"], rel=1e-9, abs=1e-15)


def test_verify_weakest_says_plainly_when_the_file_has_no_studies(capsys):
    assert main(["verify", str(EXAMPLES / "first_order.py"), "--weakest"]) == 0
    assert "declares no weakest-condition studies" in capsys.readouterr().out


def test_bench_on_a_law_without_a_benchmark_is_a_clear_error(capsys):
    assert main(["bench", "--quick", str(EXAMPLES / "first_order.py")]) == 64
    assert "declares no benchmark" in capsys.readouterr().err


def test_verify_only_file_cannot_be_simulated(capsys):
    assert main(["simulate", str(EXAMPLES / "my_law.py")]) == 64
    assert "declares no closed loop, so it cannot be simulated" in capsys.readouterr().err
