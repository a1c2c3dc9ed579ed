"""Issue 11, "A verdict you can trust": one regression test (or a few) per finding.

Each test failed on the code before the fix (see the commit that adds it).
"""

from __future__ import annotations

import textwrap
import time
import warnings
from fractions import Fraction

import pytest
import sympy as sp
import z3

from dzsym import DerivationError, sat
from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation, exact
from dzsym.errors import DerivationWarning
from dzsym.load import bundled_cases, load_cases
from dzsym.prove.check import ProverSettings, confirm_counterexample, prove_claim
from dzsym.prove.falsify import falsify
from dzsym.prove.record import record_latex, record_markdown, record_text, verdict_dict
from dzsym.prove.regions import split_regions
from dzsym.prove.suite import verify
from dzsym.prove.to_z3 import Z3Translator, assumption_constraints

pytestmark = pytest.mark.solver

x = sp.Symbol("x", real=True)
QUIET = ProverSettings(cross_check=False)


def _scalar(rate, bound, *, expect="proved", name="toy", **kw):
    return Derivation(name=name, title="toy", source="test", dynamics={x: rate}, lyapunov=x**2 / 2,
                      claims=(Claim("C", bound, expect=expect),), **kw)


# -- finding 1: floats read exactly -------------------------------------------------------------
def test_finding1_floats_are_read_exactly_as_written():
    assert exact(sp.Float("0.10000000000000000001", 30)) == sp.Rational(1, 10) + sp.Rational(1, 10**20)
    assert exact(0.1) == sp.Rational(1, 10)
    assert exact(0.1 + 0.2) == sp.Rational("0.30000000000000004")  # a Python float: shortest round-trip


def test_finding1_false_claim_with_a_long_float_is_refuted():
    derivation = _scalar(-x / 10, -sp.Float("0.10000000000000000001", 30) * x**2, expect=REFUTED)
    verdict = prove_claim(derivation, "C", QUIET)
    assert verdict.verdict == "refuted", verdict.method


def test_finding1_true_identity_with_a_19_digit_float_is_proved():
    c = sp.Float("0.1000000000000000001", 19)  # the nearest double is 0.1: rounding makes it false
    derivation = _scalar(-c * x, -sp.Rational(1000000000000000001, 10**19) * x**2)
    assert prove_claim(derivation, "C", QUIET).verdict == "proved"


# -- finding 2: one name, two symbols ------------------------------------------------------------
def test_finding2_two_symbols_with_one_name_are_refused_naming_both():
    d_real, d_pos = sp.Symbol("d", real=True), sp.Symbol("d", positive=True)
    with pytest.raises(DerivationError, match=r"two different symbols named 'd'") as info:
        Derivation(name="toy", title="t", source="t", dynamics={x: -x + d_real}, lyapunov=x**2 / 2,
                   signals=(d_real,), hypotheses=(Assumption("h", d_pos <= 1),),
                   claims=(Claim("NC", -x**2 / 2),))
    assert "positive" in str(info.value) and "real" in str(info.value)


def test_finding2_a_redeclared_symbol_is_not_called_undeclared():
    k_pos, k_real = sp.Symbol("k", positive=True), sp.Symbol("k", real=True)
    with pytest.raises(DerivationError, match="two different symbols named 'k'") as info:
        _scalar(-k_real * x, -x**2, design=(k_pos,))
    assert "undeclared" not in str(info.value)


def test_finding2_falsifier_keeps_two_symbols_with_one_name_apart():
    d_real, d_pos = sp.Symbol("d", real=True), sp.Symbol("d", positive=True)
    found = falsify(-d_real - d_pos, [], max_examples=200)  # > 0 needs d_real < -d_pos
    assert found is not None and found[d_real] < 0 < found[d_pos]


def test_finding2_z3_constants_are_keyed_by_name_and_assumptions():
    d_real, d_pos = sp.Symbol("d", real=True), sp.Symbol("d", positive=True)
    translate = Z3Translator()
    a, b = translate.variable(d_real), translate.variable(d_pos)
    assert not a.eq(b)
    solver = z3.Solver()
    solver.add(*assumption_constraints(d_pos, b), a < 0)
    assert solver.check() == z3.sat


# -- finding 3: premises checked before any proof ------------------------------------------------
def test_finding3_lyapunov_depending_on_a_signal_is_refused():
    w = sp.Symbol("w", real=True)
    with pytest.raises(DerivationError, match=r"signal w.*state with a rate"):
        Derivation(name="toy", title="t", source="t", dynamics={x: -x}, lyapunov=x**2 / 2 + w**2,
                   signals=(w,), claims=(Claim("C", 0),))


def test_finding3_contradictory_hypotheses_are_vacuous_never_proved():
    k, D = sp.symbols("k D", positive=True)
    derivation = _scalar(-k * x, 5 * x**2, design=(k, D),
                         hypotheses=(Assumption("big", k >= D + 1), Assumption("small", k < D),
                                     Assumption("harmless", D <= 100)))
    verdict = prove_claim(derivation, "C")
    assert verdict.verdict == "vacuous"
    assert verdict.status != "pass" and not verdict.passed
    assert "big" in verdict.note and "small" in verdict.note and "harmless" not in verdict.note
    assert verdict_dict(verdict)["status"] == "FAIL"


def test_finding3_a_hypothesis_against_a_sign_assumption_is_vacuous():
    k, D = sp.Symbol("k", positive=True), sp.Symbol("D", real=True)
    derivation = _scalar(-k * x, 5 * x**2, design=(k, D),
                         hypotheses=(Assumption("gain below", k <= D - 5), Assumption("D small", D <= 1)))
    verdict = prove_claim(derivation, "C")
    assert verdict.verdict == "vacuous"
    assert "k is positive" in verdict.note and "gain below" in verdict.note and "D small" in verdict.note


def test_finding3_a_file_with_no_claims_is_an_error(tmp_path):
    path = tmp_path / "empty_law.py"
    path.write_text(textwrap.dedent("""
        import sympy as sp
        from dzsym.derive.derivation import Derivation
        x = sp.Symbol("x", real=True)
        def derivations():
            return [Derivation(name="e", title="e", source="e", dynamics={x: -x}, lyapunov=x**2)]
    """))
    with pytest.raises(DerivationError, match="no claims"):
        load_cases(str(path))


def test_finding3_rate_for_a_symbol_outside_v_warns():
    z = sp.Symbol("z", real=True)
    with pytest.warns(DerivationWarning, match=r"rate for z"):
        Derivation(name="toy", title="t", source="t", dynamics={x: -x, z: -z}, lyapunov=x**2 / 2,
                   claims=(Claim("C", -x**2),))


# -- finding 4: every sign assumption honoured ---------------------------------------------------
def test_finding4_nonpositive_and_integer_are_honoured_in_confirmation():
    a = sp.Symbol("a", nonpositive=True)
    n = sp.Symbol("n", integer=True)
    z_ = sp.Symbol("z", nonzero=True, real=True)
    assert confirm_counterexample(a, [], {a: Fraction(1)}) is None
    assert confirm_counterexample(n - n**2, [], {n: Fraction(3, 2)}) is None
    assert confirm_counterexample(n - n**2 + 1, [], {n: Fraction(1)}) is not None
    assert confirm_counterexample(1 - z_**2, [], {z_: Fraction(0)}) is None


def test_finding4_falsifier_samples_inside_the_assumptions():
    a = sp.Symbol("a", nonpositive=True)
    n = sp.Symbol("n", integer=True)
    z_ = sp.Symbol("z", nonzero=True, real=True)
    assert falsify(a, [], max_examples=100) is None
    assert falsify(n - n**2, [], max_examples=100) is None
    assert falsify(1 - sp.Abs(sp.sign(z_)), [], max_examples=100) is None  # positive only at z = 0


def test_finding4_integer_claim_is_not_refuted_at_a_fraction():
    n = sp.Symbol("n", integer=True)
    derivation = Derivation(name="toy", title="t", source="t", dynamics={x: -x}, lyapunov=x**2 / 2,
                            design=(n,), claims=(Claim("C", 0, lhs=n - n**2),))
    verdict = prove_claim(derivation, "C", QUIET)
    assert verdict.verdict != "refuted", verdict.counterexample


def test_finding4_unsupported_assumption_is_refused():
    p = sp.Symbol("p", prime=True)
    with pytest.raises(DerivationError, match=r"'p'.*prime"):
        _scalar(-p * x, 0, design=(p,))


# -- finding 5: no crash loses a claim -----------------------------------------------------------
def test_finding5_heaviside_of_a_nonpolynomial_surface():
    regions = split_regions(sp.Heaviside(sp.Abs(x) - 1) * x)
    assert regions
    verdict = prove_claim(_scalar(-x - sp.Heaviside(sp.Abs(x) - 1) * x, -x**2), "C", QUIET)
    assert verdict.verdict == "proved"


def test_finding5_nonnegative_boundary_layer_does_not_crash_confirmation():
    s = sp.Symbol("s", real=True)
    eps = sp.Symbol("epsilon", nonnegative=True)
    assert confirm_counterexample(sat(s / eps) + 1, [], {s: Fraction(1), eps: Fraction(0)}) is None


def test_finding5_piecewise_without_otherwise_is_an_error_verdict_not_a_crash():
    # True wherever it is defined (x > 0), undefined elsewhere: never proved.
    derivation = _scalar(-x + sp.Piecewise((-x, x > 0)), -x**2)
    verdict = prove_claim(derivation, "C", QUIET)
    assert verdict.verdict == "error" and verdict.status != "pass"
    assert "otherwise" in verdict.note and "\n" not in verdict.note


@pytest.mark.parametrize("body, message", [
    ("return None", "returned None"),
    ("return D", "a single Derivation"),
    ("raise ValueError('bad table')", "bad table"),
])
def test_finding5_loader_errors_are_clear(tmp_path, body, message):
    path = tmp_path / "odd_law.py"
    path.write_text(textwrap.dedent(f"""
        import sympy as sp
        from dzsym.derive.derivation import Claim, Derivation
        x = sp.Symbol("x", real=True)
        D = Derivation(name="e", title="e", source="e", dynamics={{x: -x}}, lyapunov=x**2,
                       claims=(Claim("C", -x**2),))
        def derivations():
            {body}
    """))
    with pytest.raises(DerivationError, match=message):
        load_cases(str(path))


def test_finding5_matrix_lyapunov_is_refused():
    with pytest.raises(DerivationError, match="scalar"):
        Derivation(name="toy", title="t", source="t", dynamics={x: -x}, lyapunov=sp.Matrix([[x**2]]),
                   claims=(Claim("C", 0),))


def test_finding5_region_explosion_is_unknown_with_the_count():
    ys = sp.symbols("y1:13", real=True)
    rate = -x + sum(sp.sign(y) for y in ys) / 100
    derivation = _scalar(rate, -x**2 / 2 + x**2 + 1, signals=ys)
    started = time.perf_counter()
    verdict = prove_claim(derivation, "C", ProverSettings(cross_check=False, max_regions=64))
    assert verdict.verdict == "unknown"
    assert "regions" in verdict.note and "64" in verdict.note
    assert time.perf_counter() - started < 20


def test_finding5_one_crashing_claim_does_not_take_down_the_others(monkeypatch):
    import dzsym.prove.check as check

    derivation = Derivation(name="toy", title="t", source="t", dynamics={x: -x + sp.sign(x)},
                            lyapunov=x**2 / 2, claims=(Claim("A", -x**2 + sp.Abs(x)), Claim("B", x**2)))
    real_split = check.split_regions

    def split(residual, **kw):
        if residual.has(sp.Abs):
            raise RuntimeError("boom\nsecond line")
        return real_split(residual, **kw)

    monkeypatch.setattr(check, "split_regions", split)
    verdicts = verify([(derivation, c) for c in derivation.claims], settings=QUIET)
    assert [v.claim_id for v in verdicts] == ["A", "B"]
    kinds = {v.claim_id: v.verdict for v in verdicts}
    assert "error" in kinds.values()
    errored = next(v for v in verdicts if v.verdict == "error")
    assert "boom" in errored.note and "\n" not in errored.note and errored.status == "FAIL"


# -- finding 6: retry where a denominator vanishes -----------------------------------------------
def test_finding6_model_on_a_vanishing_denominator_is_retried():
    s, y = sp.symbols("s y", real=True)
    # False where 0 < y < 1/2 (s = 1: 1/y > 2); z3's first model has y = 0, where 1/y is undefined.
    derivation = Derivation(name="toy", title="t", source="t", dynamics={s: 1 / y}, lyapunov=s**2 / 2,
                            signals=(y,), claims=(Claim("C", s**2 + 1, expect=REFUTED),))
    # z3 alone (no cvc5 fallback, no falsifier head start): the retry with y != 0 must find it.
    verdict = prove_claim(derivation, "C", ProverSettings(cross_check=False, falsify_examples=1, fallback=False))
    assert verdict.verdict == "refuted", verdict.note
    assert verdict.method.startswith("z3 model")
    assert sp.Rational(verdict.counterexample["y"]) != 0


def test_finding6_a_point_where_a_denominator_vanishes_is_never_a_counterexample():
    s = sp.Symbol("s", real=True)
    eps = sp.Symbol("epsilon", nonnegative=True)
    # At eps = 0 sympy evaluates eps*sat(s/eps) to 0, but the expression is undefined there.
    residual = s * (-eps * sat(s / eps)) + sp.Abs(s) / 2
    assert confirm_counterexample(residual, [], {s: Fraction(-1, 4), eps: Fraction(0)}) is None


# -- finding 7: what was assumed is shown --------------------------------------------------------
def _premised_verdict():
    a = sp.Symbol("a_1", positive=True)
    n = sp.Symbol("n", nonpositive=True)
    derivation = Derivation(
        name="law_1 & co", title="t", source="t", dynamics={x: -a * x + n * x}, lyapunov=x**2 / 2,
        design=(a, n), hypotheses=(Assumption("gain #1", a >= 2), Assumption("cap 100%", a <= 7)),
        claims=(Claim("C_1", -x**2, without=("cap 100%",), extra=(Assumption("n small", n >= -1),)),))
    return prove_claim(derivation, "C_1", QUIET)


def test_finding7_every_output_shows_the_premises():
    verdict = _premised_verdict()
    data = verdict_dict(verdict)
    premises = data["premises"]
    assert premises["lyapunov"] == "x**2/2"
    assert premises["rates"] == {"x": str(verdict.premises.rates[0][1])}
    assert {"name": "gain #1", "formula": "a_1 >= 2"} in premises["hypotheses"]
    assert premises["assumptions"]["n"] == ["nonpositive"]
    assert premises["dropped"] == [{"name": "cap 100%", "formula": "a_1 <= 7"}]
    assert premises["added"] == [{"name": "n small", "formula": "n >= -1"}]
    text = record_text(verdict, full=True)
    markdown = record_markdown(verdict)
    for rendered in (text, markdown):
        assert "a_1 >= 2" in rendered.replace("\\ge", ">=") or "a_{1} \\geq 2" in rendered
        assert "cap 100%" in rendered and "nonpositive" in rendered


def _latex_verdicts():
    refuted = prove_claim(_scalar(-x, -2 * x**2, expect=REFUTED, name="bad_law #2"), "C", QUIET)
    k, D = sp.symbols("k D", positive=True)
    vacuous = prove_claim(_scalar(-k * x, 0, design=(k, D), hypotheses=(
        Assumption("a_1 & b", k >= D + 1), Assumption("50% off", k < D))), "C", QUIET)
    return [_premised_verdict(), refuted, vacuous]


def _text_outside_math(latex: str) -> str:
    import re

    return re.sub(r"\$[^$]*\$|\\begin\{align\*\}.*?\\end\{align\*\}", "", latex, flags=re.S)


def test_finding7_latex_is_escaped_and_parses():
    pylatexenc = pytest.importorskip("pylatexenc.latexwalker")
    import re

    for verdict in _latex_verdicts():
        latex = record_latex(verdict)
        outside = _text_outside_math(latex)
        assert not re.search(r"(?<!\\)[_&#%^]", outside), outside
        walker = pylatexenc.LatexWalker(latex, tolerant_parsing=False)
        walker.get_latex_nodes()
    latex = record_latex(_premised_verdict())
    assert r"a_{1} \geq 2" in latex and "nonpositive" in latex


def test_finding7_latex_compiles_when_an_engine_is_present(tmp_path):
    import shutil
    import subprocess

    engine = shutil.which("pdflatex")
    if engine is None:
        pytest.skip("no pdflatex; the parser-based check above always runs")
    body = "\n\n".join(record_latex(v) for v in _latex_verdicts())
    (tmp_path / "r.tex").write_text("\\documentclass{article}\\usepackage{amsmath}\\begin{document}\n"
                                    f"{body}\n\\end{{document}}\n")
    done = subprocess.run([engine, "-interaction=nonstopmode", "-halt-on-error", "r.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:]


def test_findings_do_not_warn_for_bundled_derivations():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DerivationWarning)
        assert [d for case in bundled_cases() for d in case.derivations]

