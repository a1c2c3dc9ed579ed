"""The laws the literature writes (docs/examples/): backstepping steps, ultimate boundedness, chained claims.

Each example is proved and simulated in the default run, with the mutant that breaks its kind of claim
caught; every stage (generate, sweep, check, mutate) runs on each in the slow tier.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import sympy as sp

from dzsym.derive.derivation import PROVED, REFUTED
from dzsym.errors import DerivationError
from dzsym.load import load_case
from dzsym.prove.suite import verify
from dzsym.testing.properties import HOLDS, VIOLATED, check_draw

pytestmark = [pytest.mark.solver, pytest.mark.simulation]

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
LAWS = ("sigma_mod", "backstepping", "pendulum")


def _module(name):
    spec = importlib.util.spec_from_file_location(f"literature_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def cases():
    return {name: load_case(str(EXAMPLES / f"{name}.py")) for name in LAWS}


@pytest.mark.parametrize("name", LAWS)
def test_each_law_proves_every_claim_and_holds_along_a_short_run(cases, name):
    case = cases[name]
    verdicts = verify(case.claims)
    assert all(v.passed for v in verdicts), [(v.claim_id, v.verdict, v.note) for v in verdicts]
    check = check_draw(case, t_final=1.0)
    assert all(r.outcome == HOLDS for r in check.results.values()), {k: str(r) for k, r in check.results.items()}


def test_backstepping_steps_have_their_own_candidates_and_agree_with_the_loop(cases):
    case = cases["backstepping"]
    first, last = case.derivations
    assert first.lyapunov != last.lyapunov and not first.loop_candidate and last.loop_candidate
    agreements = case.agreement()
    assert all(a.holds for a in agreements) and [a.candidate for a in agreements] == [False, True]


def test_a_tuning_function_with_its_sign_flipped_is_refuted(cases):
    case, design = cases["backstepping"], _module("backstepping").DESIGN
    law = case.law
    thetahat = design.thetahat[0]
    # thetahat' = gamma (tau_1 + w_2 z_2) with the first step's tuning function's sign flipped.
    flipped = replace(law, estimates={**law.estimates, thetahat: design.gamma * (design.taus[1][0]
                                                                                - 2 * design.taus[0][0])})
    mutant = case.rebuild(flipped)
    verdicts = {v.claim_id: v for v in verify(mutant.claims)}
    assert verdicts["B2"].verdict == REFUTED and verdicts["B2"].counterexample is not None


def test_ultimate_boundedness_is_proved_directly_and_through_its_chain(cases):
    case = cases["sigma_mod"]
    verdicts = {v.claim_id: v for v in verify(case.claims)}
    assert verdicts["G1"].verdict == PROVED and "completing the square" in verdicts["G1"].method
    chain = verdicts["G1-chain"]
    assert chain.verdict == PROVED and [c["claim"] for c in chain.extras["chain"]] == ["G1a", "G1b"]


def test_the_comparison_lemma_along_a_run_gives_the_ultimate_bound(cases):
    results = check_draw(cases["sigma_mod"], t_final=3.0).results
    result = results["ultimate"]
    assert result.outcome == HOLDS and "the ultimate bound d0/c0" in result.detail
    assert "comparison lemma" in result.source and "G1: V' <= -c0 V + d0" in result.source
    # The second inequality is checked on its own, citing its own claim.
    assert results["rate@G2"].outcome == HOLDS and results["rate@G2"].source.startswith("G2: V' <= -k_d s^2/2")


def test_a_property_of_an_inequality_the_case_lacks_is_refused(cases):
    with pytest.raises(DerivationError, match="names the inequality 'G9'"):
        replace(cases["sigma_mod"], properties=("rate@G9",))


def _without_leakage(case, estimate_name):
    law = case.law
    estimate = next(e for e in law.estimates if str(e) == estimate_name)
    sigma = next(p for p in law.design if str(p) == "sigma")
    kept = sum(term for term in sp.Add.make_args(law.estimates[estimate]) if not term.has(sigma))
    return case.rebuild(replace(law, estimates={**law.estimates, estimate: kept}))


def test_removing_the_leakage_refutes_the_ultimate_bound_and_violates_the_comparison_lemma(cases):
    mutant = _without_leakage(cases["sigma_mod"], "thetahat_1")
    derivation = mutant.derivations[0]
    (verdict,) = verify([(derivation, derivation.claim("G1"))])
    assert verdict.verdict == REFUTED and verdict.counterexample is not None
    result = check_draw(mutant, t_final=5.0).results["ultimate"]
    assert result.outcome == VIOLATED, str(result)


def test_a_chain_with_one_link_false_does_not_prove_its_conclusion(cases):
    case, module = cases["sigma_mod"], _module("sigma_mod")
    derivation = case.derivations[0]
    # G1b without the dead zone's share rho^2/(2 k_d m_min^2) of the offset: false, and so is the conclusion.
    offset = module.rho**2 / (2 * module.k_d * module.m_min**2)
    links = [replace(c, bound=c.bound - offset) if c.id == "G1b" else c for c in derivation.claims]
    links = [replace(c, bound=c.bound - offset) if c.id == "G1-chain" else c for c in links]
    broken = derivation.with_claims(*links)
    verdicts = {v.claim_id: v for v in verify([(broken, broken.claim("G1-chain"))])}
    conclusion = verdicts["G1-chain"]
    assert conclusion.verdict != PROVED and "G1b is refuted" in conclusion.method + conclusion.note
    assert [c["verdict"] for c in conclusion.extras["chain"]] == [PROVED, REFUTED]


def _dzsym(*args, cwd):
    return subprocess.run([sys.executable, "-m", "dzsym.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=3000, check=False)


@pytest.mark.slow
@pytest.mark.compiled
@pytest.mark.parametrize("name", LAWS)
def test_each_law_goes_through_every_stage(tmp_path, name):
    law = str(EXAMPLES / f"{name}.py")
    for args in (("verify", law), ("generate", "--output", "build", law), ("simulate", law, "--t-final", "2"),
                 ("sweep", law, "--samples", "4", "--t-final", "1"), ("check", law, "--out", "report")):
        result = _dzsym(*args, cwd=tmp_path)
        assert result.returncode == 0, f"{args}\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    result = _dzsym("mutate", law, "--json", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr[-3000:]
    assert '"score"' in result.stdout or "score" in result.stdout
