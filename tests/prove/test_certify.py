"""cvc5 as the second solver: its own printer, certification of z3's proofs, loud disagreement."""

from __future__ import annotations

import pytest
import sympy as sp

from dzsym import sat
from dzsym.derive.derivation import Claim, Derivation
from dzsym.load import bundled_cases, load_cases
from dzsym.prove import check
from dzsym.prove.check import ProverSettings, prove_claim
from dzsym.prove.suite import select_claims


def bundled_derivations():
    return [d for case in bundled_cases() for d in case.derivations]
from dzsym.prove.to_cvc5 import CVC5Printer, cvc5
from dzsym.prove.to_z3 import Z3Printer

pytestmark = pytest.mark.solver

x, y = sp.symbols("x y", real=True)
eps = sp.Symbol("epsilon", positive=True)
EXPRESSIONS = [
    x**3 - 2 * x * y + sp.Rational(1, 3), x / (1 + y**2), sp.Abs(x - y), sp.sign(x), sat(x / eps),
    sp.Min(x, y, 1), sp.Max(x, -y), sp.Heaviside(x), sp.Heaviside(x, 0),
    sp.Piecewise((x, x > 1), (y, x < -1), (0, True)), x * sp.Float("0.25"),
]
POINTS = [{x: 2, y: -1, eps: 1}, {x: 0, y: 3, eps: 2}, {x: -3, y: 0, eps: 1}, {x: 1, y: 1, eps: 1}]


@pytest.mark.parametrize("printer_class", [Z3Printer, CVC5Printer])
@pytest.mark.parametrize("expr", EXPRESSIONS)
@pytest.mark.parametrize("point", POINTS)
def test_both_printers_agree_with_sympy(printer_class, expr, point):
    printer = printer_class()
    backend = printer.backend
    expected = sp.nsimplify(expr.subs(point))
    solver = backend.Solver(ctx=printer.context) if printer.context is not None else backend.Solver()
    for symbol, value in point.items():
        solver.add(printer.variable(symbol) == printer.number(value))
    solver.add(printer(expr) != printer.number(expected))
    assert solver.check() == backend.unsat


def test_certify_agrees_with_z3_on_one_claim():
    derivation = next(d for d in bundled_derivations() if d.name == "wang2004")
    verdict = prove_claim(derivation, "W1", ProverSettings(certify=True, cross_check=False))
    assert verdict.verdict == "proved" and verdict.extras["certified"]
    assert all("certified by cvc5" in r.method for r in verdict.regions if r.method.startswith("z3"))


@pytest.mark.parametrize("pair", [(d, c) for d in bundled_derivations() for c in d.claims],
                         ids=lambda pair: pair[1].id)
def test_certify_agrees_with_z3_on_every_bundled_claim(pair):
    derivation, claim = pair
    plain = prove_claim(derivation, claim, ProverSettings(cross_check=False))
    certified = prove_claim(derivation, claim, ProverSettings(certify=True, cross_check=False))
    assert certified.verdict == plain.verdict, certified.note
    assert "DISAGREE" not in certified.note
    if certified.verdict == "proved":
        assert certified.extras["certified"], certified.method


def test_a_disagreement_is_loud_and_makes_the_verdict_unknown(monkeypatch):
    # A false claim (V' = -x^2 + 2|x| is not <= -x^2/2 near |x| = 1) with z3 made to answer "unsat".
    derivation = Derivation(name="toy", title="t", source="t", dynamics={x: -x + 2 * sp.sign(x)},
                            lyapunov=x**2 / 2, claims=(Claim("C", -x**2 / 2),))
    real_check = check._SolverContext.check

    def lying(self, facts, goal_positive=None, symbols=()):
        answer, solver = real_check(self, facts, goal_positive, symbols)
        if self.name == "z3" and goal_positive is not None:
            return "unsat", solver
        return answer, solver

    monkeypatch.setattr(check._SolverContext, "check", lying)
    assert prove_claim(derivation, "C", ProverSettings(cross_check=False)).verdict == "proved"  # the lie
    verdict = prove_claim(derivation, "C", ProverSettings(cross_check=False, certify=True))
    assert verdict.verdict == "unknown"
    assert "SOLVERS DISAGREE" in verdict.note
    assert any(r.method == "z3 and cvc5 disagree" for r in verdict.regions)


def test_cvc5_uses_a_context_of_its_own():
    a, b = CVC5Printer(), CVC5Printer()
    assert a.context is not b.context and a.context is not cvc5.main_ctx()


def test_select_one_claim_of_a_file_for_the_cli():
    from pathlib import Path

    from dzsym.errors import DerivationError
    from dzsym.prove.suite import verify

    corpus = str(Path(__file__).parent / "corpus" / "textbook.py")
    pairs = select_claims(load_cases(corpus), "sos-tight")
    assert [c.id for _, c in pairs] == ["sos-tight"]
    (verdict,) = verify(pairs, settings=ProverSettings(certify=True))
    assert verdict.verdict == "proved" and verdict.extras["certified"]
    with pytest.raises(DerivationError, match="no derivation or claim 'nope'.*sos-tight"):
        select_claims(load_cases(corpus), "nope")
