"""Proof certificates (docs/CERTIFICATES.md): found for proved claims, accepted by the checker, and every
kind of tampering rejected with its reason."""

from __future__ import annotations

import ast
import copy
import io
import json
import re
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest
import sympy as sp

from dzsym import Assumption, Claim, Derivation, sat
from dzsym.cli import main
from dzsym.cli.options import default_jobs
from dzsym.load import load_cases
from dzsym.pipeline import check_verify, results_from_verdicts
from dzsym.prove.certificate_check import Reader, Rejected, check_certificate, evident_sign, gram_value
from dzsym.prove.certificates import certificate_summary, find_certificate
from dzsym.report.html import render_html
from dzsym.report.markdown import render_markdown

REPOSITORY = Path(__file__).resolve().parents[2]
x = sp.Symbol("x", real=True)
k, eps, rho = sp.symbols("k epsilon rho", positive=True)
d = sp.Symbol("d", real=True)

#: A small law of its own: x' = -k sat(x/eps) + d with |d| <= rho; V = x^2/2 and V' <= rho |x| (the
#: saturated gain only helps): three pieces of sat, and Abs split where its sign is not forced.
OWN = Derivation(
    name="own_sat", title="a saturated gain against a bounded disturbance", source="tests",
    dynamics={x: -k * sat(x / eps) + d}, lyapunov=x**2 / 2, signals=(d,), design=(k, eps, rho),
    hypotheses=(Assumption("bounded", sp.Abs(d) <= rho), Assumption("gain", k >= rho)),
    claims=(Claim("OWN1", rho * sp.Abs(x), "V' <= rho |x|"),))


#: The smallest law with a switch: x' = -k sat(x/eps), V = x^2/2, V' <= 0 (three pieces of sat).
SMALL = Derivation(
    name="small_sat", title="a saturated gain", source="tests", dynamics={x: -k * sat(x / eps)},
    lyapunov=x**2 / 2, design=(k, eps), claims=(Claim("SMALL1", sp.S.Zero, "V' <= 0"),))


#: A switch with pieces the hypotheses rule out: |x| <= epsilon/2 leaves only sat's middle piece.
INSIDE = Derivation(
    name="inside_sat", title="a saturated gain inside its boundary layer", source="tests",
    dynamics={x: -k * sat(x / eps)}, lyapunov=x**2 / 2, design=(k, eps),
    hypotheses=(Assumption("below", x <= eps / 2), Assumption("above", x >= -eps / 2)),
    claims=(Claim("INSIDE1", sp.S.Zero, "V' <= 0"),))


def _pair(law, claim_id):
    for case in load_cases(law):
        for derivation, claim in case.claims:
            if claim.id == claim_id:
                return derivation, claim
    raise AssertionError(f"{law} has no claim {claim_id}")


@pytest.fixture(scope="module")
def sato():
    derivation, claim = _pair("sato2005", "S1")
    return derivation, claim, find_certificate(derivation, claim, law="sato2005")


@pytest.fixture(scope="module")
def own():
    claim = SMALL.claims[0]
    return SMALL, claim, find_certificate(SMALL, claim, law="tests")


@pytest.fixture(scope="module")
def inside():
    claim = INSIDE.claims[0]
    return INSIDE, claim, find_certificate(INSIDE, claim, law="tests")


def _leaves(node):
    if "split" in node:
        for branch in node["branches"]:
            yield from _leaves(branch)
    else:
        yield node


def test_sato_s1_is_certified_by_a_gram_block(sato):
    derivation, claim, certificate = sato
    result = check_certificate(json.loads(json.dumps(certificate)), derivation, claim)
    assert result.accepted and result.certified == len(result.leaves) == 1, result.reason
    (leaf,) = _leaves(certificate["tree"])
    assert leaf["kind"] == "sign" and leaf["gram"], "S1 needs its completed square"


def test_own_law_every_region_certified(own):
    derivation, claim, certificate = own
    result = check_certificate(certificate, derivation, claim)
    assert result.accepted, result.reason
    assert result.solver_word == 0 and result.certified == len(result.leaves) == 3


@pytest.mark.slow
def test_abs_split_both_ways_when_neither_sign_is_forced():
    claim = OWN.claims[0]
    certificate = find_certificate(OWN, claim, law="tests")
    result = check_certificate(certificate, OWN, claim)
    assert result.accepted and result.solver_word == 0, result.leaves


def test_changed_coefficient_is_rejected(sato):
    derivation, claim, certificate = sato
    tampered = copy.deepcopy(certificate)
    (leaf,) = _leaves(tampered["tree"])
    leaf["gram"][0]["matrix"][0][0] = f"2*({leaf['gram'][0]['matrix'][0][0]})"  # a changed coefficient
    result = check_certificate(tampered, derivation, claim)
    assert not result.accepted
    assert "not a sum of evidently nonnegative terms" in result.reason


def test_gram_matrix_not_psd_is_rejected(sato):
    derivation, claim, certificate = sato
    tampered = copy.deepcopy(certificate)
    (leaf,) = _leaves(tampered["tree"])
    matrix = leaf["gram"][0]["matrix"]
    matrix[0][0] = f"-({matrix[0][0]})"
    result = check_certificate(tampered, derivation, claim)
    assert not result.accepted and "not PSD" in result.reason


def test_dropped_constraint_is_rejected(own):
    derivation, claim, certificate = own
    tampered = copy.deepcopy(certificate)
    leaf = next(leaf for leaf in _leaves(tampered["tree"]) if leaf.get("premises"))
    dropped = leaf["premises"].pop(0)
    result = check_certificate(tampered, derivation, claim)
    assert not result.accepted and f"premise {dropped!r} is missing" in result.reason


def test_negative_multiplier_is_rejected(own):
    derivation, claim, certificate = own
    tampered = copy.deepcopy(certificate)
    leaf = next(leaf for leaf in _leaves(tampered["tree"]) if leaf.get("steps"))
    leaf["steps"] = [{"premise": leaf["steps"][0]["premise"], "multiplier": "-k"}]
    result = check_certificate(tampered, derivation, claim)
    assert not result.accepted and "is not evidently nonnegative" in result.reason


def test_certificate_of_another_law_with_the_same_names_is_rejected(own):
    """The checker derives V' from the law it is given, not from the certificate: the same names with
    another rate (x' = -k sat(x/epsilon) + k) and the certificate no longer fits."""
    _, claim, certificate = own
    changed = Derivation(name=SMALL.name, title=SMALL.title, source="tests", dynamics={x: -k * sat(x / eps) + k},
                         lyapunov=x**2 / 2, design=(k, eps), claims=SMALL.claims)
    result = check_certificate(certificate, changed, claim)
    assert not result.accepted and "not this region's V' - W" in result.reason


def test_infeasible_pieces_are_certified_and_a_wrong_violation_rejected(inside):
    _, claim, certificate = inside
    result = check_certificate(certificate, INSIDE, claim)
    assert result.accepted and result.certified == len(result.leaves) == 3, result.leaves
    assert [leaf.kind for leaf in result.leaves] == ["infeasible", "infeasible", "sign"]
    tampered = copy.deepcopy(certificate)
    leaf = next(leaf for leaf in _leaves(tampered["tree"]) if leaf["kind"] == "infeasible")
    leaf["violated"] = leaf["premises"][0]  # a premise the steps did not turn negative
    rejected = check_certificate(tampered, INSIDE, claim)
    assert not rejected.accepted and ("not evidently violated" in rejected.reason
                                      or "not among the premises after the steps" in rejected.reason)
    leaf = next(leaf for leaf in _leaves(copy.deepcopy(certificate)["tree"]) if leaf["kind"] == "infeasible")
    leaf["steps"] = []  # the contradiction no longer shown
    tampered = dict(certificate, tree={**certificate["tree"], "branches": [leaf, *certificate["tree"]["branches"][1:]]})
    assert not check_certificate(tampered, INSIDE, claim).accepted


def test_regions_found_in_parallel_give_the_same_certificate(inside):
    _, claim, alone = inside
    pooled = find_certificate(INSIDE, claim, law="tests", jobs=2)
    assert {**alone, "seconds_to_find": 0} == {**pooled, "seconds_to_find": 0}
    assert check_certificate(pooled, INSIDE, claim).accepted


def test_step_on_a_premise_the_region_lacks_is_rejected(own):
    derivation, claim, certificate = own
    tampered = copy.deepcopy(certificate)
    leaf = next(leaf for leaf in _leaves(tampered["tree"]) if leaf.get("steps"))
    leaf["steps"][0]["premise"] = "x - 1000 >= 0"
    result = check_certificate(tampered, derivation, claim)
    assert not result.accepted and "not among the region's premises" in result.reason


def test_missing_branch_is_rejected(own):
    derivation, claim, certificate = own
    tampered = copy.deepcopy(certificate)
    tampered["tree"]["branches"].pop()
    result = check_certificate(tampered, derivation, claim)
    assert not result.accepted and "would not cover the domain" in result.reason


def test_certificate_for_another_claim_is_rejected(sato):
    _, _, certificate = sato
    other = _pair("sato2005", "S1-eq21-corrected")
    result = check_certificate(certificate, *other)
    assert not result.accepted and "is for claim 'S1'" in result.reason
    relabelled = dict(certificate, claim=other[1].id, derivation=other[0].name)
    result = check_certificate(relabelled, *other)
    assert not result.accepted and "not this region's V' - W" in result.reason


def test_solver_word_is_counted_not_accepted(own):
    derivation, claim, certificate = own
    tampered = copy.deepcopy(certificate)
    leaf = next(_leaves(tampered["tree"]))
    leaf.clear()
    leaf.update({"kind": "solver", "solver": "z3", "reason": "test"})
    result = check_certificate(tampered, derivation, claim)
    assert result.accepted and result.solver_word == 1 and result.certified == len(result.leaves) - 1


def test_floats_and_unknown_names_are_refused(own):
    derivation, claim, certificate = own
    for bad in ("0.5*x", "__import__('os')", "y + x"):
        tampered = copy.deepcopy(certificate)
        leaf = next(_leaves(tampered["tree"]))
        leaf["residual"] = bad
        result = check_certificate(tampered, derivation, claim)
        assert not result.accepted


def test_evident_sign_and_ldl():
    a = sp.Symbol("a", nonnegative=True)
    assert evident_sign(k * x**2 + a) == "nonneg"
    assert evident_sign(k / eps + a) == "pos"
    assert evident_sign(x * k) is None
    assert evident_sign(-(k + 1) / (eps + k)) == "neg"
    assert gram_value([x, d], [[k, -k], [-k, k + eps]]) == sp.expand(k * x**2 - 2 * k * x * d + (k + eps) * d**2)
    with pytest.raises(Rejected, match="not PSD"):
        gram_value([x, d], [[1, 2], [2, 1]])
    with pytest.raises(Rejected, match="not symmetric"):
        gram_value([x, d], [[1, 0], [1, 1]])


def test_reader_takes_the_truth_values_of_a_piecewise():
    """A region restated before its Piecewise is split names ``(0, True)`` (theorem 2's projection of beta)."""
    read = Reader({x, k})
    assert read("k*Piecewise((x, x > 0), (0, True))") == k * sp.Piecewise((x, x > 0), (0, True))
    for bad in ("Truex + x", "None", "lambda"):
        with pytest.raises(Rejected):
            read(bad)


def _code_lines(source: str) -> int:
    """Lines holding code: not blank, not only a comment, not part of a docstring (tokenize and ast)."""
    docstrings = set()
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body and \
                isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and \
                isinstance(body[0].value.value, str):
            docstrings.update(range(body[0].lineno, body[0].end_lineno + 1))
    code = set()
    skipped = (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER)
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type not in skipped:
            code.update(range(token.start[0], token.end[0] + 1))
    return len(code - docstrings)


def test_checker_size_is_as_documented():
    """docs/CERTIFICATES.md states the checker's size; this keeps the statement true."""
    source = (REPOSITORY / "dzsym/prove/certificate_check.py").read_text(encoding="utf-8")
    page = (REPOSITORY / "docs/CERTIFICATES.md").read_text(encoding="utf-8")
    stated = re.search(r"`dzsym/prove/certificate_check.py` is (\d+) lines \(`wc -l`\), (\d+) of them code", page)
    assert stated, "docs/CERTIFICATES.md no longer states the checker's size"
    assert (int(stated.group(1)), int(stated.group(2))) == (len(source.splitlines()), _code_lines(source))


def test_checker_imports_no_solver_and_no_float_library():
    code = ("import sys, dzsym.prove.certificate_check; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('z3', 'cvc5', 'scipy', 'cvxpy', 'casadi')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.solver
def test_verify_writes_and_certificate_check_reads(tmp_path, capsys):
    folder = tmp_path / "certs"
    assert main(["verify", "sato2005", "--certificates", str(folder), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["claims"]
    proved = [r for r in rows if r["verdict"] == "proved"]
    assert proved and all(r["certificate"]["accepted"] and r["certificate"]["certified"] == r["certificate"]["regions"]
                          for r in proved)
    assert main(["certificate", "check", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "certificates accepted" in out
    path = next(folder.glob("*.json"))
    data = json.loads(path.read_text())
    (leaf,) = _leaves(data["tree"])
    leaf["gram"][0]["matrix"][0][0] = "-1"
    path.write_text(json.dumps(data))
    assert main(["certificate", "check", str(folder)]) == 1
    assert "REJECTED" in capsys.readouterr().out


def test_certificate_check_bad_input(tmp_path, capsys):
    assert main(["certificate", "check", str(tmp_path)]) == 64
    (tmp_path / "x.json").write_text("{not json")
    assert main(["certificate", "check", str(tmp_path)]) == 64
    (tmp_path / "x.json").write_text(json.dumps({"format": "other"}))
    assert main(["certificate", "check", str(tmp_path)]) == 64
    assert "certificate" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize(("law", "claim_id"), [("wang2004", "W1"), ("sato2005", "S1"), ("jasim_t1", "T1"),
                                               ("jasim_t2", "T2"), ("docs/examples/first_order.py", "F1")])
def test_bundled_claims_share_certified(law, claim_id):
    """Issue 29's measure: at least 90% of every bundled claim's regions (and the tour's law's) carry a
    certificate the checker accepts, read back from its JSON (theorem 2: minutes, on every core)."""
    derivation, claim = _pair(law, claim_id)
    certificate = find_certificate(derivation, claim, law=law, jobs=default_jobs())
    result = check_certificate(json.loads(json.dumps(certificate)), derivation, claim)
    assert result.accepted, result.reason
    assert result.certified >= 0.9 * len(result.leaves), [leaf for leaf in result.leaves if not leaf.accepted]


def test_declared_coordinates_are_in_the_certificate_and_checked():
    x1, x2, x3 = sp.symbols("x1 x2 x3", real=True)
    lam = sp.Symbol("lambda", positive=True)
    s_new = sp.Symbol("s", real=True)
    combination = lam**2 * x1 + 2 * lam * x2 + x3
    chain = Derivation(
        name="chain", title="a chain in raw error coordinates", source="tests",
        dynamics={x1: x2, x2: x3, x3: -k * sat(combination / eps) - lam**2 * x2 - 2 * lam * x3},
        lyapunov=combination**2 / 2, design=(k, lam, eps), claims=(Claim("CHAIN", sp.S.Zero, "V' <= 0"),),
        coordinates={s_new: combination})
    claim = chain.claims[0]
    certificate = find_certificate(chain, claim, law="tests")
    assert certificate["coordinates"]["replaced"] == ["x3"]
    result = check_certificate(certificate, chain, claim)
    assert result.accepted and result.solver_word == 0, result.leaves
    tampered = copy.deepcopy(certificate)
    tampered["coordinates"]["definitions"][0][1] = "lambda**2*x1 + 3*lambda*x2 + x3"
    assert not check_certificate(tampered, chain, claim).accepted


@pytest.mark.solver
def test_check_report_shows_the_certified_regions(tmp_path, own):
    section = check_verify(load_cases("sato2005"), certificates=tmp_path / "certs")
    proved = [e for e in section["claims"] if e["verdict"] == "proved"]
    assert proved and all(e["certificate"]["certified"] == e["certificate"]["regions"] for e in proved)
    results = results_from_verdicts([], sections={"verify": section})
    line = "Certificate: 1/1 regions by certificate, 0 on a solver&#x27;s word"
    assert line.replace("&#x27;", "'") in render_markdown(results) and line in render_html(results)
    # A region on a solver's word is listed with its conditions and why.
    derivation, claim, certificate = own
    tampered = copy.deepcopy(certificate)
    next(_leaves(tampered["tree"])).update(kind="solver", solver="z3", reason="no sign argument found")
    proved[0]["certificate"] = certificate_summary(check_certificate(tampered, derivation, claim))
    results = results_from_verdicts([], sections={"verify": section})
    listed = "rests on z3's word: no sign argument found"
    assert f"- solver on `{proved[0]['certificate']['uncertified'][0]['conditions']}`: {listed}" in \
        render_markdown(results)
    assert listed.replace("'", "&#x27;") in render_html(results)
