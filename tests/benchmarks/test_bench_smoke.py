"""Smoke test of ``dzsym bench``'s machinery on a tiny horizon: JSON structure and agreement, never timings."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from dzsym.benchmarks.peers import PEERS as OPTIONAL_PEERS
from dzsym.load import bundled_cases, load_case

pytestmark = pytest.mark.compiled

VARIANTS = ("c_reference", "c_reference_final_only", "c_reference_full", "dzsym_compiled",
            "dzsym_compiled_final_only", "dzsym_compiled_full", "dzsym_simulate", "lambdify_solve_ivp")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    from dzsym.benchmarks.runner import QUICK, run_benchmarks
    from dzsym.codegen.build import find_c_compiler

    if find_c_compiler() is None:
        pytest.skip("no C compiler")
    config = replace(QUICK, t_final=0.05, reps=2, slow_reps=1, batch_draws=3, batch_t_final=0.01,
                     sweep_draws=20, sweep_t_final=0.01, sweep_chunk=8, prove=False,
                     directory=str(tmp_path_factory.mktemp("bench")))
    cases = [case for case in bundled_cases() if case.benchmark is not None]
    return run_benchmarks(cases, config, progress=lambda message: None, command="test")


def test_json_structure(results):
    again = json.loads(json.dumps(results))  # JSON-ready: no NumPy scalars, no NaN surprises
    assert [p["name"] for p in again["problems"]] == ["sato2005", "jasim_t2"]
    for problem in again["problems"]:
        variants = problem["variants"]
        assert set(VARIANTS) <= set(variants)
        for label, entry in variants.items():
            assert {"seconds_per_run", "ratio_to_c", "agreement", "void", "final_state",
                    "error_vs_reference"} <= set(entry), label
            assert entry["seconds_per_run"] > 0
            assert len(entry["final_state"]) == problem["n_states"]
        assert variants["dzsym_compiled"]["ns_per_step"] > 0
        assert variants["lambdify_solve_ivp"]["rhs_calls"] > 0
        assert set(problem["output_cost"]) >= {"final_state_only", "decimation_10", "full"}
        assert {"thread_speedup", "seconds", "agreement", "void"} <= set(problem["batch"])
    assert again["sweep"]["draws"] == 20 and again["sweep"]["peak_rss_mib"] > 0
    assert again["targets"] and all("met" in row for row in again["targets"])


def test_variants_agree_on_the_final_state(results):
    for problem in results["problems"]:
        variants = problem["variants"]
        for label in VARIANTS:
            entry = variants[label]
            assert entry["agreement"]["agrees"], (problem["name"], label, entry["agreement"])
            assert not entry["void"] and entry["ratio_to_c"] is not None
        assert not problem["batch"]["void"]
        assert problem["batch"]["agreement"]["threads_vs_serial"]["difference"] == 0.0


def test_a_disagreeing_variant_is_void():
    from dzsym.benchmarks.runner import agreement, state_difference

    assert state_difference([1.0, 2.0], [1.0, 2.0]) == 0.0
    assert state_difference([1.0, np.nan], [1.0, 2.0]) == float("inf")
    verdict = agreement([1.0, 2.1], [1.0, 2.0], tolerance=1e-8, against_name="c_reference")
    assert not verdict["agrees"] and verdict["difference"] == pytest.approx(0.05)


def test_interleaved_rotates_and_counts():
    from dzsym.benchmarks.runner import interleaved

    order = []
    times = interleaved({"a": (lambda: order.append("a"), 2), "b": (lambda: order.append("b"), 1),
                         "c": (lambda: order.append("c"), 2)})
    assert order == ["a", "b", "c", "c", "a"]
    assert [len(times[k]) for k in "abc"] == [2, 1, 2]


def test_reference_checks_the_parameter_order():
    from dzsym.benchmarks.reference import reference_source
    from dzsym.errors import CodegenError

    sato2005 = load_case("sato2005")
    text = reference_source(sato2005).read_text()
    assert " ".join(str(p) for p in sato2005.loop.parameters) in text
    with pytest.raises(CodegenError, match="declares no benchmark"):
        reference_source(load_case("wang2004"))


PEERS = ("dzsym_adaptive", "dzsym_adaptive_no_events", "dzsym_adaptive_simulate", "casadi_cvodes_vm",
         "solve_ivp_compiled_rhs")


def test_the_adaptive_peers_report_their_accuracy(results):
    for problem in results["problems"]:
        variants = problem["variants"]
        assert "solve_ivp_compiled_rhs" in variants
        installed = {peer.label for peer in OPTIONAL_PEERS if peer.label not in problem["peers_skipped"]}
        assert set(problem["ladders"]) == {"dzsym_adaptive", "casadi_cvodes_vm", *installed}
        assert "dzsym_adaptive" in variants, problem["ladders"]["dzsym_adaptive"]
        for label in PEERS:
            if label in variants:
                entry = variants[label]
                assert {"seconds_per_run", "ratio_to_c", "speedup_vs_solve_ivp", "as_accurate_as_solve_ivp",
                        "error_vs_reference", "agreement"} <= set(entry), label
        adaptive = variants["dzsym_adaptive"]
        assert adaptive["as_accurate_as_solve_ivp"] and adaptive["agreement"]["agrees"]
        assert adaptive["integrator"]["accepted_steps"] > 0
        rows = problem["events_study"]["rows"]
        assert rows and all({"events", "no_events", "rk4_same_cost"} <= set(row) for row in rows)
    names = {row["target"] for row in results["targets"]}
    assert any("dzsym_adaptive >=" in name for name in names)
    assert any("casadi_cvodes_vm" in name for name in names)


def test_the_commands_benchmark_reads_a_childs_own_wall_time_memory_and_exit_code():
    """``dzsym bench --commands`` times each command as a fresh child (os.wait4: its own peak RSS); the
    figures are checked for what they are, never against a time."""
    from dzsym.benchmarks.commands import COMMANDS, time_command
    from dzsym.cli.bench import format_commands

    measured = time_command(("list", "wang2004"))
    assert measured["exit_code"] == 0 and measured["wall_seconds"] > 0 and measured["peak_rss_mib"] > 10
    assert measured["cpu_seconds"] <= measured["wall_seconds"] * 4  # one child, a few threads at most
    refused = time_command(("simulate", "wang2004", "--t-final", "-1"))
    assert refused["exit_code"] == 64 and "--t-final" in refused["stderr_tail"]
    target = COMMANDS[0]
    row = {"label": target.label, **measured, "target_seconds": target.seconds, "target_peak_mib": target.peak_mib,
           "ratio": measured["wall_seconds"] / target.seconds, "memory_ratio": None, "met": False, "ran": True}
    text = format_commands({"machine": {"cpu_count": 2}, "commands": [row],
                            "per_draw": {"law": "sato2005", "t_final": 1.0, "seconds_per_draw": 2e-3,
                                         "seconds_per_run": 1e-3, "ratio": 2.0, "target": 3.0, "met": True}})
    assert target.label in text and "MISSED" in text and "ratio 2.00" in text


def test_every_peer_runs_or_is_skipped_saying_why(results):
    """diffrax and numbalsoda are optional (dzsym[peers]): each is a variant as accurate as solve_ivp, at the
    tolerance the ladder found, or it is listed as skipped with the reason its package did not import."""
    for problem in results["problems"]:
        for peer in OPTIONAL_PEERS:
            entry = problem["variants"].get(peer.label)
            if entry is None:
                reason = problem["peers_skipped"].get(peer.label)
                # skipped for its package, or run with no tolerance of the ladder as accurate as solve_ivp
                assert (reason is not None and "does not import" in reason) or peer.label in problem["ladders"], (
                    problem["name"], peer.label)
            else:
                assert entry["agreement"]["agrees"] and entry["as_accurate_as_solve_ivp"], (peer.label, entry)
                assert entry["rtol"] in results["config"]["rtol_ladder"] and "blind" in entry["switches"]
