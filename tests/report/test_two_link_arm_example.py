"""The two-link arm with a dead zone per joint (docs/examples/two_link_arm.py) through every stage, by the
commands docs/TOUR.md shows for it, run as written; its input channels drawn independently; the plant's
facts checked for the declared M and C; and the issue's mutants caught (the skew-symmetry lost, one
joint's robust gain removed, one channel's dead-zone bound violated by the draws)."""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import casadi
import numpy as np
import pytest
import sympy as sp

from dzsym.derive.manipulator import manipulator_loop
from dzsym.load import load_case
from dzsym.model.deadzone import DeadZoneBounds
from dzsym.sweep.search import DrawSpace
from dzsym.testing.properties import check_rate_at_states
from dzsym.testing.strategies import case_samples

DOCS = Path(__file__).resolve().parents[2] / "docs"
EXAMPLE = DOCS / "examples" / "two_link_arm.py"


def _tour_commands() -> list:
    """The ``dzsym ... two_link_arm.py`` lines of the tour's section on several inputs."""
    section = (DOCS / "TOUR.md").read_text(encoding="utf-8").split("Several inputs, a dead zone on each", 1)[1]
    section = section.split("\n## ", 1)[0]
    return [line.strip().split("  #")[0].strip() for line in section.splitlines()
            if line.strip().startswith("dzsym ") and "two_link_arm.py" in line]


def _dzsym(command: str, cwd) -> subprocess.CompletedProcess:
    argv = [sys.executable, "-m", "dzsym.cli", *shlex.split(command)[1:]]
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=600, check=False)


@pytest.fixture(scope="module")
def case():
    return load_case(str(EXAMPLE))


@pytest.mark.solver
@pytest.mark.simulation
@pytest.mark.compiled
def test_arm_goes_through_every_stage(tmp_path):
    shutil.copy(EXAMPLE, tmp_path / "two_link_arm.py")
    commands = _tour_commands()
    stages = [c.split()[1] for c in commands]
    assert stages == ["list", "verify", "generate", "simulate", "sweep", "check", "simulate"], stages
    for command in commands:
        result = _dzsym(command, tmp_path)
        wanted = 1 if "--set b_r_2" in command else 0
        assert result.returncode == wanted, f"{command}\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
        if command.split()[1] == "verify":
            assert "A1 " in result.stdout and "proved" in result.stdout
            assert "A1-no-skew" in result.stdout and "A1-no-gain-2" in result.stdout
        if "--set b_r_2" in command:
            assert "rate: VIOLATED" in result.stdout
    assert (tmp_path / "two_link_arm.png").stat().st_size > 0
    assert (tmp_path / "report" / "report.html").is_file()
    # The generated C takes and gives vectors: the controller's v and the dead zone's v and u have 2 entries.
    built = tmp_path / "build" / "two_link_arm"
    header = (built / "two_link_arm.h").read_text()
    for kind in ("controller", "adaptation", "dead_zone", "rhs", "outputs", "rk4_step"):
        assert f"int two_link_arm_{kind}(" in header
    functions = casadi.FileDeserializer(str(built / "two_link_arm.casadi")).unpack()  # one list, in kind order
    by_name = {f.name(): f for f in functions}
    assert by_name["two_link_arm_controller"].size_out(0) == (2, 1)
    assert by_name["two_link_arm_dead_zone"].size_in(0) == (2, 1)
    assert by_name["two_link_arm_dead_zone"].size_out(0) == (2, 1)


def test_plant_facts_are_checked_for_the_declared_M_and_C(case):
    module = _module()
    plant = module.PLANT
    assert all(fact.holds for fact in plant.facts())
    # The same C q' from another factorization: M' - 2C is no longer skew-symmetric, and the check says so.
    other = replace(plant, coriolis=module.NOT_SKEW)
    fact = other.skew_symmetry()
    assert not fact.holds and "FAILS" in str(fact)
    q = sp.Matrix(plant.qdot)
    assert sp.expand((other.coriolis - plant.coriolis) * q) == sp.zeros(2, 1)
    names = [check.name for check in case.design_conditions()]
    assert names == ["symmetric inertia", "skew-symmetry of M' - 2C", "disturbance bound 1", "disturbance bound 2"]
    assert all(check.holds for check in case.design_conditions())


def test_law_on_a_C_without_skew_symmetry_fails_at_sampled_states(case):
    """The same law on the plant written with NOT_SKEW (the same motion, C' q' = C q'): its loop breaks the
    claimed rate between the states runs visit, where the law on the plant's own C holds it."""
    module = _module()
    loop = manipulator_loop(module.PLANT_NOT_SKEW, case.law, estimates=module.ESTIMATES, reference=module.REFERENCE,
                            filter_pole=module.lam, design_values=module.DESIGN_VALUES, dead_zones=module.DEAD_ZONES,
                            initial_state=module.INITIAL_STATE,
                            extra_outputs={"robust_margin": case.loop.outputs["robust_margin"]})
    draws = case_samples(case, 2, seed=3)
    assert all(check_rate_at_states(case, draw).outcome == "holds" for draw in draws)
    assert all(check_rate_at_states(case, draw, loop=loop).outcome == "violated" for draw in draws)


def test_regressor_is_refused_when_the_dynamics_are_not_linear_in_theta():
    module = _module()
    theta = module.theta
    nonlinear = replace(module.PLANT, gravity=sp.Matrix([theta[3] ** 2, theta[4]]))
    with pytest.raises(Exception, match="not linear in theta"):
        nonlinear.regressor(sp.symbols("b1 b2"), sp.symbols("a1 a2"))


def test_each_channel_is_drawn_in_its_own_bounds_independently(case):
    (first, b1), (second, b2) = case.channel_bounds()
    assert first.parameter_names == ("b_r_1", "b_l_1", "m_r_1", "m_l_1")
    assert second.parameter_names == ("b_r_2", "b_l_2", "m_r_2", "m_l_2")
    space = DrawSpace(case)
    rng = np.random.default_rng(0)
    draws = [space.to_draw(space.random(rng)) for _ in range(400)]
    for name, (lo, hi) in (("b_r_1", b1.b_r), ("b_l_1", b1.b_l), ("m_r_1", b1.m), ("b_r_2", b2.b_r),
                           ("b_l_2", b2.b_l), ("m_r_2", b2.m)):
        values = np.array([d.parameters[name] for d in draws])
        assert values.min() >= lo and values.max() <= hi, name
    for j in (1, 2):
        assert all(d.parameters[f"m_l_{j}"] == d.parameters[f"m_r_{j}"] for d in draws)
    ones, twos = (np.array([d.parameters[f"b_r_{j}"] for d in draws]) for j in (1, 2))
    # Independent draws: the sample correlation of 400 is within 4 standard errors (1/sqrt(400)) of 0.
    assert abs(np.corrcoef(ones, twos)[0, 1]) < 4 / np.sqrt(400)
    samples = case_samples(case, 4, seed=1)
    assert len({s.parameters["b_r_1"] for s in samples}) == 4 and len({s.parameters["b_r_2"] for s in samples}) == 4


@pytest.mark.solver
def test_mutant_without_skew_symmetry_and_without_one_robust_gain_are_refuted():
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "verify", str(EXAMPLE), "--json"],
                            capture_output=True, text=True, timeout=600, check=False)
    assert result.returncode == 0, result.stderr[-2000:]
    claims = {c["id"]: c for c in json.loads(result.stdout)["claims"]}
    assert claims["A1"]["verdict"] == "proved"
    assert claims["A1-no-gain-2"]["verdict"] == "refuted" and claims["A1-no-skew"]["verdict"] == "refuted"
    point = claims["A1-no-gain-2"]["counterexample"]
    # Joint 2's robust gain below its disturbance: k*_2 < |d_2| at the counterexample.
    assert sp.Rational(point["k_star2"]) < abs(sp.Rational(point["d_2"]))


def test_draws_past_one_channels_bound_violate_the_claim(case):
    """Joint 2's dead zone drawn beyond its declared bounds (|d_2| up to 1.1 > k*_2 = 0.5): the claimed rate
    fails at sampled states; the same seed's draws inside the declared bounds hold, so the failure is the
    bound's, not the law's. (Along a run: the tour's ``dzsym simulate ... --set b_r_2=1.0``.)"""
    wide = replace(case, bounds=(case.bounds[0], DeadZoneBounds(b_r=(0.8, 1.0), b_l=(-1.0, -0.8), m=(1.0, 1.1))))
    inside, outside = case_samples(case, 2, seed=3), case_samples(wide, 2, seed=3)
    assert all(0.8 <= d.parameters["b_r_2"] <= 1.0 for d in outside)
    assert all(check_rate_at_states(case, draw).outcome == "holds" for draw in inside)
    assert all(check_rate_at_states(case, draw).outcome == "violated" for draw in outside)


@pytest.mark.solver
@pytest.mark.simulation
@pytest.mark.compiled
@pytest.mark.slow
def test_mutate_kills_one_joints_robust_term_removed(tmp_path):
    result = _dzsym(f"dzsym mutate {EXAMPLE} --operator drop --json --jobs 1", tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout)
    outcomes = {m["description"]: m for m in report["outcomes"]}
    removed = outcomes["command term -k_star2*phihat_2*tanh(s_2/epsilon) of v_2 dropped"]
    assert removed["stages"]["proof"] == "killed" and removed["stages"]["properties"] == "killed", removed
    assert not report["survivors"]
    equivalent = sorted(m["description"] for m in report["outcomes"] if m["equivalent"])
    assert equivalent == ["command term Y_2_1*phihat_2*thetahat_1 of v_2 dropped",
                          "command term Y_2_4*phihat_2*thetahat_4 of v_2 dropped"]


def _module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("two_link_arm_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
