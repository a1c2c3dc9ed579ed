"""``dzsym verify`` end to end: JSON shape, exit codes, a user's own derivation file, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest
import sympy as sp

from dzsym import DerivationError
from dzsym.cli import main
from dzsym.derive.derivation import Assumption, Claim, Derivation

USER_FILE = textwrap.dedent('''
    import sympy as sp
    from dzsym.derive.derivation import Assumption, Claim, Derivation

    x, d = sp.symbols("x d", real=True)
    k, rho = sp.symbols("k rho", positive=True)

    def derivations():
        return [Derivation(
            name="scalar", title="scalar robust law", source="a test",
            dynamics={x: -k * x - rho * sp.sign(x) + d}, lyapunov=x**2 / 2,
            signals=(d,), design=(k, rho),
            hypotheses=(Assumption("bounded disturbance", sp.Abs(d) <= rho),),
            claims=(Claim("U1", -k * x**2), Claim("U2", -2 * k * x**2, expect="refuted")),
        )]
''')


def test_user_file_through_the_cli(tmp_path, capsys):
    path = tmp_path / "my_law.py"
    path.write_text(USER_FILE)
    code = main(["verify", str(path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    verdicts = {c["id"]: c for c in out["claims"]}
    assert verdicts["U1"]["verdict"] == "proved" and verdicts["U1"]["counterexample"] is None
    assert verdicts["U2"]["verdict"] == "refuted" and verdicts["U2"]["counterexample"]
    assert set(verdicts["U1"]) >= {"id", "derivation", "verdict", "method", "seconds", "counterexample"}


def test_unexpected_refutation_exits_one(tmp_path, capsys):
    path = tmp_path / "wrong.py"
    path.write_text(USER_FILE.replace('expect="refuted"', 'expect="proved"'))
    assert main(["verify", str(path)]) == 1
    assert "counterexample" in capsys.readouterr().out


@pytest.mark.solver
def test_bundled_claim_by_id(capsys):
    assert main(["verify", "S1", "--json"]) == 0
    (claim,) = json.loads(capsys.readouterr().out)["claims"]
    assert claim["id"] == "S1" and claim["verdict"] == "proved"


@pytest.mark.parametrize("fmt, marker", [("latex", r"\begin{align*}"), ("markdown", "$$"), ("text", "V' =")])
def test_record_formats(fmt, marker, capsys):
    assert main(["verify", "S1-eq21", "--format", fmt]) == 0
    assert marker in capsys.readouterr().out


def test_bad_target_is_a_clear_error(capsys):
    assert main(["verify", "no-such-claim"]) == 64
    assert "no derivation or claim 'no-such-claim'" in capsys.readouterr().err


def test_user_file_with_an_error_is_reported(tmp_path, capsys):
    path = tmp_path / "broken.py"
    path.write_text("raise RuntimeError('boom')\n")
    assert main(["verify", str(path)]) == 64
    assert "boom" in capsys.readouterr().err


x, y = sp.symbols("x y", real=True)
c = sp.Symbol("c", positive=True)


def _derivation(**changes):
    fields = dict(name="t", title="t", source="t", dynamics={x: -c * x}, lyapunov=x**2, design=(c,),
                  claims=(Claim("C", 0),))
    fields.update(changes)
    return Derivation(**fields)


def test_claim_on_undeclared_symbol():
    with pytest.raises(DerivationError, match="undeclared symbol.*y"):
        _derivation(claims=(Claim("C", -y * x**2),))


def test_hypothesis_that_is_not_a_relation():
    with pytest.raises(DerivationError, match="not a relation"):
        Assumption("h", x + 1)
    with pytest.raises(DerivationError, match="constant"):
        Assumption("h", sp.Integer(1) > 0)


def test_unsupported_function():
    """sin and the other smooth functions of dzsym.model.smooth are supported; asin is not, in one line."""
    with pytest.raises(DerivationError, match="unsupported function asin") as raised:
        _derivation(dynamics={x: -c * sp.asin(x)})
    assert "\n" not in str(raised.value)
    _derivation(dynamics={x: -c * sp.sin(x)})


def test_cli_runs_as_a_program():
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "verify", "--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "examples:" in result.stdout


@pytest.mark.solver
def test_claims_decided_in_two_processes_give_the_same_verdicts_in_order():
    from dzsym.load import load_case
    from dzsym.prove.suite import claims_of, verify

    pairs = claims_of([load_case("sato2005")])
    serial = verify(pairs)
    parallel = verify(pairs, jobs=2)
    assert [(v.claim_id, v.verdict, v.counterexample) for v in parallel] == \
        [(v.claim_id, v.verdict, v.counterexample) for v in serial]
