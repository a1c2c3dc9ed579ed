"""``dzsym simulate --method adaptive`` on every bundled law and the tour's law (issue 22)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dzsym.cli import main

pytestmark = pytest.mark.simulation

TOUR_LAW = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")
LAWS = ["wang2004", "sato2005", "jasim_t1", "jasim_t2", TOUR_LAW]


@pytest.mark.parametrize("target", LAWS, ids=["wang2004", "sato2005", "jasim_t1", "jasim_t2", "first_order"])
def test_adaptive_simulate_checks_every_property_with_an_error_estimate(target, capsys):
    assert main(["simulate", target, "--method", "adaptive", "--t-final", "0.3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["method"] == "adaptive" and summary["simulations"] == 2
    assert summary["integrator"]["accepted_steps"] > 0
    # The integrated properties carry the estimate from the run at a tenth of the tolerances.
    estimated = {k: p for k, p in summary["properties"].items() if k in ("lyapunov", "dissipation", "energy")}
    assert estimated and all(0 <= p["error"] < 1e-2 for p in estimated.values())
    assert all(p["holds"] for p in summary["properties"].values())


def test_adaptive_simulate_reports_the_time_to_enter_omega_eps(capsys):
    assert main(["simulate", "jasim_t1", "--method", "adaptive", "--t-final", "1.5"]) == 0
    assert "measured omega_eps_entry" in capsys.readouterr().out


def test_adaptive_simulate_still_finds_a_violation(capsys):
    # Outside the proof's hypotheses (Phi_max below the truth) V rises over a window by far more than
    # the estimated error: violated (exit 1), as with RK4, not inconclusive.
    code = main(["simulate", "jasim_t1", "--sets", "paper", "--set", "Phi_max=0.3", "--init", "Phihat=0.2",
                 "--t-final", "1", "--method", "adaptive", "--property", "dissipation_windows"])
    assert code == 1
    assert "dissipation_windows: VIOLATED" in capsys.readouterr().out


def test_adaptive_simulate_refuses_a_tolerance_its_estimate_cannot_reach(capsys):
    assert main(["simulate", "wang2004", "--method", "adaptive", "--rtol", "1e-14"]) == 64
    err = capsys.readouterr().err
    assert "--rtol 1e-14" in err and err.count("\n") == 1


def test_sparse_samples_do_not_make_a_correct_law_violated(capsys):
    # Samples 0.2 s apart: a trapezoid of the dissipated integral over those samples over-counts a
    # convex decay by 0.028 whatever the tolerances, so a pair of runs on the same sample times once
    # called this correct law violated with an estimated error of 5e-9. The properties are read at
    # every accepted step, not at the samples kept.
    code = main(["simulate", TOUR_LAW, "--method", "adaptive", "--dt", "0.2", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["properties"]["dissipation"]["outcome"] == "holds"
