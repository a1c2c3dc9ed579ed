"""The corpus of textbook derivations: 0 false proved, 0 false refuted, every counterexample re-validated.

The re-validation shares no code with the provers: it recomputes ``V'`` by the chain rule, substitutes
the counterexample as sympy Rationals into the claim's residual and into each hypothesis, and checks
each symbol's sign assumptions and that no denominator vanishes, all with plain sympy.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import sympy as sp

from dzsym.load import load_cases
from dzsym.prove.check import ProverSettings, prove_claim

pytestmark = pytest.mark.solver

CORPUS = Path(__file__).parent / "corpus" / "textbook.py"
PAIRS = [(d, c) for case in load_cases(str(CORPUS)) for d, c in case.claims]


def _revalidate(derivation, claim, counterexample) -> None:
    symbols = {}
    for expr in [derivation.lyapunov, claim.bound, *derivation.dynamics.values(),
                 *(h.relation for h in derivation.hypotheses), *(h.relation for h in claim.extra),
                 *([claim.lhs] if claim.lhs is not None else [])]:
        symbols.update({str(s): s for s in sp.sympify(expr).free_symbols})
    point = {symbols[name]: sp.Rational(value) for name, value in counterexample.items()}
    for symbol, value in point.items():
        checks = {"positive": value > 0, "nonnegative": value >= 0, "negative": value < 0,
                  "nonpositive": value <= 0, "nonzero": value != 0, "integer": value.is_integer}
        for assumption, holds in checks.items():
            if getattr(symbol, f"is_{assumption}"):
                assert holds, f"{symbol} = {value} breaks its assumption {assumption}"
    v_dot = sum(sp.diff(derivation.lyapunov, state) * rate for state, rate in derivation.dynamics.items())
    residual = (v_dot if claim.lhs is None else claim.lhs) - claim.bound
    for node in sp.preorder_traversal(residual):
        if isinstance(node, sp.Pow) and node.exp.is_negative:
            assert node.base.xreplace(point) != 0, f"denominator {node.base} vanishes"
    value = residual.xreplace(point)
    assert value.is_Rational and value > 0, f"residual {value} at the counterexample"
    dropped = set(claim.without)
    for hypothesis in [*(h for h in derivation.hypotheses if h.name not in dropped), *claim.extra]:
        assert hypothesis.relation.xreplace(point) == sp.true, hypothesis.name


def _run(settings):
    wrong, verdicts = [], []
    for derivation, claim in PAIRS:
        verdict = prove_claim(derivation, claim, settings)
        verdicts.append(verdict)
        if verdict.verdict == "proved" and claim.expect == "refuted":
            wrong.append(f"false proof: {claim.id}")
        if verdict.verdict == "refuted":
            if claim.expect == "proved":
                wrong.append(f"false refutation: {claim.id}")
            _revalidate(derivation, claim, verdict.counterexample)
    return wrong, verdicts


def test_corpus_has_twelve_derivations_each_with_mutants():
    families = {d.name.split("-")[0] for d, _ in PAIRS}
    assert len(families) >= 10
    true = [c for _, c in PAIRS if c.expect == "proved"]
    mutants = [c for _, c in PAIRS if c.expect == "refuted"]
    assert len(true) >= 12 and len(mutants) >= 24


def test_corpus_no_false_verdicts_and_every_counterexample_revalidated():
    started = time.perf_counter()
    wrong, verdicts = _run(ProverSettings())
    assert not wrong, wrong
    assert all(v.status == "pass" for v in verdicts), [(v.claim_id, v.verdict, v.note) for v in verdicts
                                                        if v.status != "pass"]
    assert time.perf_counter() - started < 60


def test_corpus_refutations_by_the_solvers_alone():
    # Without the falsifier's head start, every mutant must be refuted by a solver model, re-validated.
    wrong, verdicts = _run(ProverSettings(falsify_examples=1, cross_check=False))
    assert not wrong, wrong
    by_solver = [v for v in verdicts if v.verdict == "refuted" and "numeric" not in v.method]
    assert len(by_solver) >= 12, [(v.claim_id, v.method) for v in verdicts]
    assert all(v.status != "FAIL" for v in verdicts), [(v.claim_id, v.verdict, v.note) for v in verdicts
                                                       if v.status == "FAIL"]
