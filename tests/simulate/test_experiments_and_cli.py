"""The experiments as data (short horizon) and the simulate/sweep commands."""

from __future__ import annotations

import json

import pytest

from dzsym.load import load_case

pytestmark = pytest.mark.simulation


def test_paper001_experiment_returns_figures_and_numbers(tmp_path):
    from dzsym.experiments import paper001

    result = paper001.run(load_case("wang2004"), load_case("sato2005"), t_final=2.0, dt=1e-4)
    assert result.settings["method"] == "adaptive"
    assert sorted(result.figures) == [f"fig{k:02d}" for k in range(4, 12)]
    assert set(paper001.REPORTED) <= set(result.measured) | {"fig07 fraction |s/eps|>=1 eps=0.1"}
    assert all(v == v and v >= 0 for v in result.measured.values())
    paths = result.save(tmp_path)
    assert all(p.stat().st_size > 1000 for p in paths)
    assert "fig04 W case 1" in result.table()


def test_paper000_experiment_returns_figures_and_numbers():
    from dzsym.experiments import paper000

    result = paper000.run(load_case("jasim_t1"), load_case("jasim_t2"), t_final=1.0, dt=1e-4)
    assert sorted(result.figures) == ["fig02", "fig03", "fig04", "fig05"]
    assert result.measured["T1 Psihat_1 final"] <= 15.53


def test_the_experiments_rk4_runs_measure_what_the_adaptive_runs_measure():
    """RK4 stays available (``method="rk4"``). Both integrate the same loops: the envelopes agree to 1e-3
    relative, ten times what RK4's step error across the switches moved them by over 4 s (at most 5.7e-5
    on paper 001's envelopes, 2.3e-4 on paper 000's difference of two runs, measured)."""
    from dzsym.experiments import paper001

    laws = load_case("wang2004"), load_case("sato2005")
    fine = paper001.run(*laws, t_final=1.0, dt=1e-4)
    rk4 = paper001.run(*laws, t_final=1.0, dt=1e-4, method="rk4")
    assert rk4.settings["method"] == "rk4" and fine.settings["method"] == "adaptive"
    for key, value in fine.measured.items():
        if "fraction" not in key:  # a count of samples past a threshold, not a smooth figure
            assert value == pytest.approx(rk4.measured[key], rel=1e-3), key


def test_simulate_command_json_and_exit_code(capsys):
    from dzsym.cli import main

    assert main(["simulate", "jasim_t1", "--t-final", "0.5", "--json", "--in-memory"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["properties"]["in_sets"]["holds"]


def test_simulate_command_reports_a_broken_hypothesis(capsys):
    from dzsym.cli import main

    code = main(["simulate", "jasim_t1", "--sets", "paper", "--set", "Phi_max=0.3", "--init", "Phihat=0.2",
                 "--t-final", "1", "--in-memory", "--property", "dissipation_windows"])
    assert code == 1
    assert "dissipation_windows: VIOLATED" in capsys.readouterr().out


def test_bad_set_is_a_usage_error(capsys):
    from dzsym.cli import main

    assert main(["simulate", "wang2004", "--set", "k_d"]) == 64
    assert "NAME=VALUE" in capsys.readouterr().err


def test_sweep_command(capsys):
    from dzsym.cli import main

    assert main(["sweep", "jasim_t1", "--samples", "2", "--t-final", "0.5"]) == 0
    assert "worst case" in capsys.readouterr().out


def test_targeted_sweep_command(capsys):
    from dzsym.cli import main

    assert main(["sweep", "wang2004", "--samples", "6", "--t-final", "0.25", "--search", "targeted", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["search"] == "targeted" and summary["outcome"] == "holds"
    assert summary["simulations"] >= 6
    for worst in summary["worst"].values():
        assert worst["source"].startswith("W1") or worst["source"].startswith("the projection")
        assert worst["error"] is not None or worst["margin"] is None


def test_a_failing_sweep_prints_replay_commands_and_its_seed(tmp_path, capsys):
    from dzsym.cli import main

    law = tmp_path / "wrong_sign.py"
    law.write_text("from dzsym.load import load_case\nfrom dzsym.testing.mutants import flip_adaptation_sign\n"
                   "CASE = flip_adaptation_sign(load_case('jasim_t2')).case\n")
    assert main(["sweep", str(law), "--samples", "2", "--t-final", "1", "--seed", "3"]) == 1
    out = capsys.readouterr().out
    assert "VIOLATED" in out and f"replay: dzsym simulate {law} --set " in out and "--set b_r=" in out
    assert f"seed 3; rerun the sweep: dzsym sweep {law} --samples 2 --seed 3 --search random" in out
