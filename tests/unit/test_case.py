"""The per-law record: Case validation, the loader, proof-loop agreement, matrix assumptions, the public face."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import dzsym
from dzsym.derive.assumptions import matrix_inequality, positive_definite, positive_semidefinite
from dzsym.derive.case import Case, Preset, check_agreement
from dzsym.errors import DerivationError, ModelError
from dzsym.load import bundled_cases, bundled_names, load_case, load_cases
from dzsym.sweep.search import DrawSpace
from dzsym.testing.strategies import EDGE_FRACTIONS, edge_draws

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"


@pytest.fixture(scope="module")
def cases():
    return {case.name: case for case in bundled_cases()}


def test_every_bundled_law_is_one_complete_case(cases):
    assert tuple(cases) == bundled_names() == ("wang2004", "sato2005", "jasim_t1", "jasim_t2")
    for case in cases.values():
        assert case.origin == f"derivations/{case.name}.py"
        assert case.loop is not None and case.loop.name == case.name
        assert case.properties and case.horizons and case.bounds and case.state_box
        assert case.design_conditions is not None


def test_design_values_are_stated_once(cases):
    """The loop's defaults are the design values the design-condition checks read."""
    gain = next(r for r in cases["wang2004"].design_conditions() if r.name == "robust gain")
    assert gain.values["k_star"] == cases["wang2004"].loop.defaults[sp.Symbol("k_star", positive=True)]
    assert not hasattr(dzsym.wang2004_example(), "design")


@pytest.mark.parametrize("name", ["wang2004", "sato2005", "jasim_t1", "jasim_t2"])
def test_bundled_derivations_agree_with_their_loops(cases, name):
    agreements = cases[name].agreement()
    assert agreements and all(a.holds for a in agreements), [str(a) for a in agreements]
    assert all(a.worst < 1e-12 for a in agreements)


def test_agreement_refutes_a_loop_with_one_sign_retyped(cases):
    case = cases["wang2004"]
    loop = case.loop
    index = loop.states.index(next(s for s in loop.states if str(s) == "phihat"))
    wrong = replace(loop, rhs=tuple(-r if i == index else r for i, r in enumerate(loop.rhs)))
    agreement = check_agreement(case.derivations[0], wrong)
    assert not agreement.holds and agreement.state == "phihat" and agreement.worst > 0.5


def test_agreement_names_a_derivation_symbol_the_loop_does_not_define(cases):
    loop = replace(cases["wang2004"].loop, realization={})
    with pytest.raises(DerivationError, match="has no expression in closed loop"):
        check_agreement(cases["wang2004"].derivations[0], loop)


def test_findings_are_not_held_to_the_loop(cases):
    """T1-dense-G and T1-full-B vary the structure on purpose: only the proved derivation is the loop's."""
    assert [d.name for d in cases["jasim_t1"].realized] == ["jasim_t1"]


def test_a_law_file_whose_loop_disagrees_is_refused(tmp_path):
    text = (EXAMPLES / "direct_law.py").read_text(encoding="utf-8")
    retyped = text.replace("rhs=(a * x + gain * u,", "rhs=(a * x - gain * u,")
    assert retyped != text
    path = tmp_path / "retyped.py"
    path.write_text(retyped, encoding="utf-8")
    with pytest.raises(DerivationError, match="DISAGREE.*rate of s"):
        load_case(str(path))


def test_case_validation_names_the_field():
    derivation = load_case("wang2004").derivations[0]
    loop = load_case("wang2004").loop
    with pytest.raises(DerivationError, match="unknown properties"):
        Case("x", "x", "x", derivations=(derivation,), loop=loop, properties=("stable",))
    with pytest.raises(DerivationError, match="state_box names"):
        Case("x", "x", "x", derivations=(derivation,), loop=loop, state_box={"q": (0, 1)})
    with pytest.raises(DerivationError, match="preset 'p' names"):
        Case("x", "x", "x", derivations=(derivation,), loop=loop, presets={"p": Preset(parameters={"nope": 1})})
    with pytest.raises(DerivationError, match="not a dzsym Derivation"):
        Case("x", "x", "x", derivations=("W1",))
    with pytest.raises(DerivationError, match="duplicate derivation names"):
        Case("x", "x", "x", derivations=(derivation, derivation))
    with pytest.raises(ModelError, match="no preset 'nope'"):
        load_case("jasim_t1").preset_values("nope")


def test_a_case_without_a_loop_says_which_stage_it_cannot_reach():
    (case,) = load_cases(str(EXAMPLES / "my_law.py"))
    assert case.name == "my_law" and case.loop is None
    with pytest.raises(DerivationError, match="declares no closed loop, so it cannot be simulated"):
        case.require_loop("simulated")


def test_loader_errors(tmp_path):
    with pytest.raises(DerivationError, match="neither a bundled law"):
        load_cases("no_such_law")
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(DerivationError, match="not a Python file"):
        load_cases(str(tmp_path / "notes.txt"))
    (tmp_path / "empty.py").write_text("x = 1\n")
    with pytest.raises(DerivationError, match="declares no law"):
        load_cases(str(tmp_path / "empty.py"))
    (tmp_path / "none.py").write_text("def derivations():\n    return None\n")
    with pytest.raises(DerivationError, match="returned None"):
        load_cases(str(tmp_path / "none.py"))


def test_a_law_file_imports_its_own_helpers(tmp_path):
    (tmp_path / "helper.py").write_text("import sympy as sp\nK = sp.Symbol('k', positive=True)\n")
    (tmp_path / "law.py").write_text(
        "import sympy as sp\nfrom helper import K\nfrom dzsym import Claim, Derivation\n"
        "x = sp.Symbol('x', real=True)\n"
        "def derivations():\n"
        "    return [Derivation(name='h', title='h', source='h', dynamics={x: -K * x}, lyapunov=x**2 / 2,\n"
        "                       design=(K,), claims=(Claim('H1', -K * x**2),))]\n")
    (case,) = load_cases(str(tmp_path / "law.py"))
    assert case.claims[0][1].id == "H1"


def test_matrix_assumptions_use_the_sound_minors():
    p, q, r = sp.symbols("p q r", real=True)
    semidefinite = positive_semidefinite("M >= 0", sp.Matrix([[p, q], [q, r]])).relation
    # every principal minor, so diag(0, -1) (leading minors 0, 0) is excluded
    assert semidefinite.subs({p: 0, q: 0, r: -1}) == sp.false
    assert semidefinite.subs({p: 1, q: 0, r: 0}) == sp.true
    definite = positive_definite("M > 0", sp.Matrix([[p, q], [q, r]])).relation
    assert definite.subs({p: 1, q: 0, r: 1}) == sp.true and definite.subs({p: 1, q: 1, r: 1}) == sp.false
    b = sp.Symbol("b", real=True)
    dissipation = matrix_inequality("A3", sp.Matrix([[2 * b]]), sp.Matrix([[-1]])).relation
    assert dissipation == (-2 * b - 1 >= 0)
    with pytest.raises(DerivationError, match="not symmetric"):
        positive_semidefinite("bad", sp.Matrix([[p, q], [r, p]]))


def test_the_public_face_is_sorted_and_the_old_name_gone():
    assert dzsym.__all__ == sorted(dzsym.__all__)
    with pytest.raises(AttributeError, match="no attribute 'Hypothesis'"):
        dzsym.Hypothesis  # noqa: B018 - renamed to Assumption


def test_agreement_refutes_a_simulated_v_assembled_apart_from_the_proofs(cases):
    """The loop's V output must be the derivation's V: here it keeps a number where the proof has a parameter."""
    case = cases["jasim_t1"]
    sigma_1 = next(p for p in case.loop.parameters if str(p) == "sigma_1")
    frozen = case.loop.outputs["V"].xreplace({sigma_1: case.loop.defaults[sigma_1]})
    wrong = replace(case.loop, outputs={**case.loop.outputs, "V": frozen})
    agreement = check_agreement(case.realized[0], wrong)
    assert not agreement.holds and agreement.state.startswith("V")


def test_agreement_refutes_a_feedforward_with_lambda_for_lambda_v(cases):
    """Paper 001's u_fd = x_d^(n) - Lambda_v^T x_tilde; with Lambda in the loop the proof's s' is not the loop's."""
    import sympy as sp

    from dzsym.model.filtered_error import lambda_vector

    case = cases["sato2005"]
    loop = case.loop
    u_fd = next(k for k in loop.realization if str(k) == "u_fd")
    lam = next(p for p in loop.parameters if str(p) == "lambda")
    right = loop.realization[u_fd]
    x_tilde = [loop.outputs[f"x_tilde_{k + 1}"] for k in range(2)]
    x_d = loop.outputs["x_d"]
    wrong_ff = sp.diff(x_d, loop.time, 2) - sum(c * e for c, e in zip(lambda_vector(2, lam), x_tilde))
    edited = replace(loop, rhs=tuple(r.xreplace({right: wrong_ff}) for r in loop.rhs),
                     realization={**loop.realization, u_fd: wrong_ff})
    assert edited.rhs != loop.rhs
    assert not check_agreement(case.realized[0], edited).holds


def test_design_values_are_checked_against_the_claims_hypotheses(cases):
    rows = {row.name: row for row in cases["wang2004"].design_check()}
    assert rows["robust gain"].holds and rows["slope bounds"].holds
    broken = {row.name: row for row in cases["wang2004"].design_check({"k_star": 0.5})}["robust gain"]
    assert not broken.holds and broken.values["k_star"] == 0.5 and "BROKEN" in str(broken)
    # Hypotheses on states or signals (|d| <= rho) are not conditions on the design values.
    assert "disturbance bound" not in rows
    # Under the paper's projection sets the true |Psi| is outside them (docs/FINDINGS.md, finding 4).
    paper = {row.name: row for row in cases["jasim_t1"].design_check(preset="paper")}
    consistent = {row.name: row for row in cases["jasim_t1"].design_check()}
    assert not paper["Psi_1 projection"].holds and consistent["Psi_1 projection"].holds


def test_design_extremes_move_each_bounded_design_value_to_its_hypothesis_bound():
    wang = load_case("wang2004")
    edges = wang.design_extremes()
    values = wang.hypothesis_values
    assert edges == {"k_star": pytest.approx(values["rho"] / values["m_min"])}  # robust gain k* >= rho/m_min
    # The bound moves with the values it is read at, and stays a bound the hypothesis allows.
    assert all(row.holds for row in wang.design_check(edges))
    sato = load_case("sato2005")
    edges = sato.design_extremes()
    assert set(edges) == {"k_d", "delta"}
    assert all(row.holds for row in sato.design_check(edges))
    assert not all(row.holds for row in sato.design_check({"k_d": 0.99 * edges["k_d"]}))  # past the edge: broken


def test_edge_draws_start_at_the_edges_of_the_sets_and_boxes():
    case = load_case("jasim_t1")
    draws = edge_draws(case)
    assert len(draws) == len(EDGE_FRACTIONS)
    low, high, inside = draws
    for draw in draws:
        assert draw.parameters["b_r"] == case.bounds.b_r[1] and draw.parameters["b_l"] == case.bounds.b_l[0]
        assert draw.parameters["m_r"] == draw.parameters["m_l"] == case.bounds.m[1]
        case.loop.parameter_vector(draw.parameters)  # admissible values
    assert low.initial_state["Phihat"] == case.loop.defaults[next(p for p in case.loop.parameters
                                                                   if str(p) == "Phi_min")]
    assert high.initial_state["Phihat"] == 2.0 and low.initial_state["Phihat"] < inside.initial_state["Phihat"] < 2.0
    # The observer starts at the other end from the state it estimates.
    assert low.initial_state["Zhat_1"] == -low.initial_state["z_1"] != 0


def test_design_ranges_are_drawn_and_must_keep_the_hypotheses():
    wang = load_case("wang2004")
    low, high = wang.design_ranges["epsilon"]
    space = DrawSpace(wang)
    assert "epsilon" in space.names
    drawn = [space.to_draw(u).parameters["epsilon"] for u in (np.zeros(space.size), np.ones(space.size))]
    assert drawn == [low, high]
    with pytest.raises(DerivationError, match=r"design_ranges\['k_star'\] end 0.5 breaks 'robust gain'"):
        replace(wang, design_ranges={"k_star": (0.5, 3.0)})
    with pytest.raises(DerivationError, match="not a parameter of the loop"):
        replace(wang, design_ranges={"nope": (0.1, 0.2)})
    with pytest.raises(DerivationError, match="low < high"):
        replace(wang, design_ranges={"epsilon": (0.1, 0.01)})


def test_edge_draws_take_declared_design_ranges_at_their_fractions():
    wang = load_case("wang2004")
    low, high = wang.design_ranges["epsilon"]
    drawn = [d.parameters["epsilon"] for d in edge_draws(wang)]
    assert drawn == pytest.approx([low + f * (high - low) for f in EDGE_FRACTIONS])


def _direct_law_with_a_step(tmp_path, *, flag: str, rate: str = "") -> str:
    """direct_law.py with a second derivation of its own candidate (a step's ``s^2/2``), as a file."""
    text = (EXAMPLES / "direct_law.py").read_text(encoding="utf-8")
    step = f'''
STEP = Derivation(
    name="direct_law_step", title="the error's own step", source="docs/TOUR.md",
    dynamics={{s: a * x + g * (m * command(s, x, x_d_rate, g) + d) - x_d_rate{rate}}},
    lyapunov=s**2 / 2, signals=(x, x_d_rate, g, d, thetahat, phihat), unknowns=(a, m),
    design=(k_d, gamma, eta, eps, k_star, m_min, rho), {flag}
    claims=(Claim("D0", (a * x + g * (m * command(s, x, x_d_rate, g) + d) - x_d_rate) * s, "V1' = s s'"),),
)
CASE = replace(CASE, derivations=(DERIVATION, STEP))
'''
    path = tmp_path / "two_steps.py"
    path.write_text("from dataclasses import replace\n" + text + step, encoding="utf-8")
    return str(path)


def test_two_derivations_with_their_own_candidates_load(tmp_path):
    case = load_case(_direct_law_with_a_step(tmp_path, flag="loop_candidate=False,"))
    agreements = case.agreement()
    assert [a.derivation for a in agreements] == ["direct_law", "direct_law_step"]
    assert all(a.holds for a in agreements) and [a.candidate for a in agreements] == [True, False]


def test_a_step_whose_candidate_is_unmarked_is_refused_naming_the_candidate(tmp_path):
    with pytest.raises(DerivationError, match=r"DISAGREE.*V \(the simulated candidate\).*loop_candidate=False") as error:
        load_case(_direct_law_with_a_step(tmp_path, flag=""))
    assert "retyped" not in str(error.value)


def test_a_step_whose_rate_differs_is_refused_naming_the_state(tmp_path):
    with pytest.raises(DerivationError, match=r"'direct_law_step' and its loop DISAGREE.*rate of s.*the loop's is") as error:
        load_case(_direct_law_with_a_step(tmp_path, flag="loop_candidate=False,", rate=" + x"))
    assert "retyped" not in str(error.value) and "rate of s is not the closed loop's" in str(error.value)
