"""dzsym mutate on the tour's law: every edit that changes the loop is killed, and each stage is scored."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dzsym.cli import main
from dzsym.load import load_case
from dzsym.mutate import held_to_sets, mutants, run_mutants
from dzsym.pipeline import run_checks
from dzsym.report.html import render_html
from dzsym.report.markdown import render_markdown
from dzsym.simulate.integrate import simulate
from dzsym.testing.properties import check_run

pytestmark = [pytest.mark.solver, pytest.mark.simulation]

FIRST_ORDER = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")


@pytest.fixture(scope="module")
def report():
    return run_mutants(load_case(FIRST_ORDER))


def test_the_catalogue_edits_the_law_once_for_proof_and_loop():
    case = load_case(FIRST_ORDER)
    found = {m.id: m for m in mutants(case)}
    operators = {m.operator for m in found.values()}
    assert {"flip", "scale", "swap", "zero"} <= operators
    flip = next(m for m in found.values() if m.description == "rate of thetahat with the wrong sign")
    thetahat = next(s for s in case.loop.states if str(s) == "thetahat")
    index = case.loop.states.index(thetahat)
    assert flip.case.loop.rhs[index] == -case.loop.rhs[index]            # the simulated loop
    assert flip.case.derivations[0].dynamics[thetahat] == -case.derivations[0].dynamics[thetahat]  # the proof
    assert flip.case.agreement()[0].holds


def test_every_non_equivalent_mutant_is_killed_and_the_equivalents_say_why(report):
    assert report.scored and not report.survivors
    reasons = {o.description: o.equivalent for o in report.outcomes if o.equivalent}
    # A larger gain keeps every claim true (proved for the edited law): a correct law, not a missed mistake.
    assert reasons["k_d times 2 in the command"].startswith("every claim is proved for the edited law")
    assert all(r.startswith(("the loop's right-hand side is unchanged", "every claim is proved")) for r in
               reasons.values())
    assert report.score("proof") > 0.6 and 0 < report.score("properties") < 1
    # The zeroed gains the loop refuses cannot run at all; of the mutants that can, the properties
    # alone (the claim's rate at every sample, the edge draws) kill at least 90% (issue 17).
    assert len(report.runnable) < len(report.scored) and report.simulation_score >= 0.9


def test_a_flipped_update_is_killed_by_the_proof_with_a_counterexample(report):
    flip = next(o for o in report.outcomes if o.description == "rate of phihat with the wrong sign")
    assert flip.stages["proof"] == "killed" and "confirmed counterexample" in flip.details["proof"]


def test_the_cli_prints_the_scores_and_writes_json(tmp_path, capsys):
    out = tmp_path / "mutants.json"
    code = main(["mutate", FIRST_ORDER, "--operator", "flip", "--write", str(out)])
    printed = capsys.readouterr().out
    assert code == 0 and "killed by: inputs" in printed
    data = json.loads(out.read_text())
    assert data["case"] == "first_order" and data["score"]["any"] == 1.0 and not data["survivors"]


def test_a_case_without_a_law_cannot_be_mutated(capsys):
    direct = str(Path(FIRST_ORDER).with_name("direct_law.py"))
    assert main(["mutate", direct]) == 64
    assert "declares no law to mutate" in capsys.readouterr().err


def test_a_removed_projection_is_held_to_the_laws_set_not_its_own():
    """Theorem 1 without Phihat's projection: the estimate leaves the law's set, whatever the mutant declares."""

    def check_in_sets(run):
        return check_run(law, run, properties=["in_sets"])["in_sets"]

    law = load_case("jasim_t1")
    unprojected = next(m for m in mutants(law) if m.description == "the projection of Phihat removed")
    parameters = {"Phi_max": 0.3}
    run = simulate(unprojected.case.loop, t_final=0.5, dt=1e-4, compiled=False, parameters=parameters,
                   initial_state={"Phihat": 0.2})
    assert run["Phihat"].max() > 0.3
    assert check_in_sets(run).holds  # against its own (fewer) sets, the mutant looks fine
    held = check_in_sets(held_to_sets(law, run, parameters))
    assert not held.holds and "Phihat" in held.signal


def test_mutants_run_in_parallel_give_the_serial_outcomes_in_catalogue_order():
    case = load_case(FIRST_ORDER)
    flips = lambda m: m.operator in ("flip", "zero")  # noqa: E731
    serial = run_mutants(case, select=flips, jobs=1)
    parallel = run_mutants(case, select=flips, jobs=2)
    assert [o.id for o in parallel.outcomes] == [o.id for o in serial.outcomes]
    assert [(o.stages, o.details, o.equivalent) for o in parallel.outcomes] == \
        [(o.stages, o.details, o.equivalent) for o in serial.outcomes]


def test_the_mutation_section_of_the_report(tmp_path):
    case = load_case(FIRST_ORDER)
    results = run_checks([case], skip=("verify", "weakest", "generated", "experiments", "properties"),
                         include=("mutation",), jobs=2)
    section = results["sections"]["mutation"]
    law = section["laws"][0]
    assert section["status"] == "pass" and law["case"] == "first_order" and law["survivors"] == []
    assert law["properties_of_runnable"] >= 0.9 and law["runnable"] < law["mutants"] - law["equivalent"]
    markdown, html = render_markdown(results), render_html(results)
    assert "## Mutation score: pass" in markdown and "| first_order | 28 |" in markdown
    assert "Mutation score" in html and "properties alone" in html
    # Not asked for, it is skipped and says how to ask.
    quick = run_checks([case], skip=("verify", "weakest", "generated", "experiments"))
    assert quick["sections"]["mutation"]["status"] == "skipped"
    assert "dzsym check --mutate" in quick["sections"]["mutation"]["note"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["jasim_t1", "jasim_t2"])
def test_properties_alone_kill_nine_in_ten_of_the_mutants_of_theorems_1_and_2(name):
    """Issue 17's score: along runs alone about 70% (the runs live in the boundary layer); with the rate
    read at sampled states, at least 90% (docs/MUTATION.md)."""
    report = run_mutants(load_case(name), jobs=2)
    assert not report.survivors
    assert report.simulation_score >= 0.9 > report.score("properties", runnable=True)
