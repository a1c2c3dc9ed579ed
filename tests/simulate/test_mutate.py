"""dzsym mutate on the tour's law: every edit that changes the loop is killed, and each stage is scored."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
import sympy as sp

from dzsym.cli import main
from dzsym.errors import SimulationError
from dzsym.load import load_case
from dzsym.model.filtered_error import sat
from dzsym.mutate import _harsh, held_to_sets, mutants, run_mutants
from dzsym.pipeline import run_checks
from dzsym.report.html import render_html
from dzsym.report.markdown import render_markdown
from dzsym.simulate.integrate import functions_for, simulate
from dzsym.testing.properties import check_run
from dzsym.testing.strategies import edge_draws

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
    assert all("the run stages agree" in r for r in reasons.values() if r.startswith("every claim is proved"))
    # Equal at a few random points is no reason: eps doubled in sat(s/eps) agrees wherever |s| > 2 eps,
    # and inside that band it is a weaker law, which the proof refutes.
    doubled = next(o for o in report.outcomes if o.description == "epsilon times 2 in the command")
    assert not doubled.equivalent and doubled.stages["proof"] == "killed"
    assert not report.not_applied  # every edit of the tour's law changes it
    assert report.score("proof") > 0.6 and 0 < report.score("properties") < 1
    # The zeroed gains the loop refuses cannot run at all; of the mutants that can, the properties
    # alone (the claim's rate at every sample, the edge draws) kill at least 90% (issue 17).
    assert len(report.runnable) < len(report.scored) and report.simulation_score >= 0.9


def test_a_flipped_update_is_killed_by_the_proof_with_a_counterexample(report):
    flip = next(o for o in report.outcomes if o.description == "rate of phihat with the wrong sign")
    assert flip.stages["proof"] == "killed" and "confirmed counterexample" in flip.details["proof"]
    # Along runs, the kill is counted on a draw where the unmutated law holds.
    assert flip.stages["properties"] == "killed" and "the unmutated law holds on this draw" in flip.details["properties"]


def test_a_harsh_kill_is_not_counted_where_the_unmutated_law_fails_on_the_same_draw():
    """k_d doubled is a correct law (every claim proved). At an RK4 step of 1 s (``method="rk4"``; the
    adaptive runs choose their own steps) its runs blow up, and so do the law's own on the same draws: that
    is the integrator's failure, no evidence against the edit."""
    case = load_case(FIRST_ORDER)
    coarse = replace(case, horizons=replace(case.horizons, dt=1.0))
    doubled = next(m for m in mutants(coarse) if m.description == "k_d times 2 in the command")
    draw = edge_draws(coarse)[0]
    for loop in (coarse.loop, doubled.case.loop):  # the premise: both blow up on this draw
        with pytest.raises(SimulationError, match="exceeds its bound"):
            simulate(loop, t_final=coarse.horizons.t_final, dt=1.0, parameters=draw.parameters,
                     initial_state=draw.initial_state, compiled=False)
    outcome, detail = _harsh(coarse, doubled, draws=1, method="rk4")
    assert outcome == "survived", detail
    assert "not evidence, the unmutated law fails there too" in detail and "the law: a run blew up" in detail
    # At the law's own step the law holds on the same draws, and the same stage can kill: a flipped update.
    flipped = next(m for m in mutants(case) if m.description == "rate of thetahat with the wrong sign")
    outcome, detail = _harsh(case, flipped, draws=2)
    assert outcome == "killed" and "the unmutated law holds on this draw" in detail


def _law_with_an_unmatched_swap(case):
    """The tour's law with thetahat's update written with sat(s/eps) in place of s_eps: the catalogue's
    swap of s for s_eps finds a sat to work from but no s_eps to replace."""
    law = case.law
    thetahat = next(e for e in law.estimates if str(e) == "thetahat")
    rate = sp.sympify(law.estimates[thetahat])
    tuning_error = next(e for e in sp.preorder_traversal(rate) if e.is_Add and e.has(sat))
    saturation = next(e for e in sp.preorder_traversal(rate) if isinstance(e, sat))
    return replace(law, estimates={**law.estimates, thetahat: rate.xreplace({tuning_error: saturation})})


def test_an_edit_that_matches_nothing_is_not_applied_never_equivalent():
    case = load_case(FIRST_ORDER)
    law = _law_with_an_unmatched_swap(case)
    edited = case.rebuild(law)
    found = {m.description: m for m in mutants(edited)}
    unmatched = found["s instead of s_eps in the rate of thetahat"]
    assert unmatched.not_applied and "matches nothing" in unmatched.not_applied
    assert not found["s instead of s_eps in the rate of phihat"].not_applied
    report = run_mutants(edited, select=lambda m: m.operator == "swap")
    outcome = next(o for o in report.outcomes if o.id == unmatched.id)
    assert outcome.not_applied and not outcome.equivalent and outcome not in report.scored
    assert report.as_dict()["not_applied"] == 1 and report.as_dict()["equivalent"] == 0


def test_s_eps_inside_abs_is_swapped():
    """sympy keeps |s_eps| as Abs(epsilon*sat(s/epsilon) - s): the swap still reaches it (theorem 1)."""
    law = load_case("jasim_t1")
    swap = next(m for m in mutants(law) if m.description == "s instead of s_eps in the rate of Psihat_1")
    assert not swap.not_applied
    rate = swap.case.law.estimates[next(e for e in law.law.estimates if str(e) == "Psihat_1")]
    assert not rate.has(sat) and rate != law.law.estimates[next(e for e in law.law.estimates if str(e) == "Psihat_1")]


def test_the_mutants_compiled_libraries_leave_the_cache_and_the_laws_stay(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("DZSYM_CACHE_DIR", str(cache))
    cache.mkdir()
    (cache / "notes.txt").write_text("not dzsym's\n")
    case = load_case(FIRST_ORDER)
    functions_for(case.loop, compiled=True)  # the law's own library, in the cache before the run
    before = sorted(p.name for p in cache.iterdir())
    assert any(name.startswith("first_order-") for name in before)
    during = []

    def look(outcome):  # after each mutant, before the run ends: its sweep stage compiled it
        during.append(sorted(p.name for p in cache.iterdir()))
    run_mutants(case, select=lambda m: m.id == "flip-1", progress=look)
    assert [name for name in during[0] if "_mutant" in name]
    after = sorted(p.name for p in cache.iterdir())  # the law's adaptive library, compiled for its runs, stays
    assert set(before) <= set(after) and not [name for name in after if "_mutant" in name]
    before = after

    def interrupt(outcome):
        look(outcome)
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        run_mutants(case, select=lambda m: m.id in ("flip-2", "flip-3"), progress=interrupt)
    assert [name for name in during[-1] if "_mutant" in name]
    assert sorted(p.name for p in cache.iterdir()) == before  # interrupted, the same: the law's and the user's


def test_the_cli_prints_the_scores_and_writes_json(tmp_path, capsys):
    out = tmp_path / "mutants.json"
    code = main(["mutate", FIRST_ORDER, "--operator", "flip", "--write", str(out)])
    printed = capsys.readouterr().out
    assert code == 0 and "killed by: inputs" in printed and "0 not applied" in printed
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
