"""Single precision: `dzsym generate --precision single` writes float32 C beside the double C, and the
float32 controller runs in the closed loop against the float64 one (docs/DEPLOY.md)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.functions import loop_functions
from dzsym.codegen.single import single_precision_functions
from dzsym.load import load_case
from dzsym.testing.properties import HOLDS
from dzsym.testing.sampled import check_sampled

REPOSITORY = Path(__file__).resolve().parents[2]
TOUR_LAW = REPOSITORY / "docs" / "examples" / "first_order.py"
DZSYM = [sys.executable, "-m", "dzsym.cli"]
#: float32's unit roundoff is 2**-24 = 6e-8; a command of up to ~100 rounded operations whose terms
#: cancel to a tenth of their size loses at most ~100 x 10 x 6e-8 = 6e-5 of its scale: 1e-4 is that
#: bound, rounded up. A double controller would sit at ~1e-14, so the test also shows float32 is used.
FLOAT32_RELATIVE = 1e-4


def _dzsym(*args, cwd):
    return subprocess.run([*DZSYM, *args], check=False, capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.mark.compiled
def test_generate_single_writes_float32_c_beside_the_double_c(tmp_path):
    out = tmp_path / "gen"
    done = _dzsym("generate", "--precision", "single", "--output", str(out), "wang2004", str(TOUR_LAW), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    for name in ("wang2004", "first_order"):
        folder = out / f"{name}-float32"
        manifest = json.loads((folder / "manifest.json").read_text())
        assert manifest["codegen_options"]["casadi_real"] == "float"
        assert "#define casadi_real float" in (folder / f"{name}.c").read_text()
        assert not (out / name).exists()  # the double folder is not written, nor replaced
    fresh = _dzsym("generate", "--check", "--precision", "single", "--output", str(out), "wang2004", cwd=tmp_path)
    assert fresh.returncode == 0, fresh.stderr
    # the double generation of the same folder is its own: --check of double says it is missing
    stale = _dzsym("generate", "--check", "--output", str(out), "wang2004", cwd=tmp_path)
    assert stale.returncode == 1 and "wang2004/wang2004.c (missing)" in stale.stderr


def test_bad_precision_is_refused_in_one_line(tmp_path):
    done = _dzsym("generate", "--precision", "half", "--output", str(tmp_path), "wang2004", cwd=tmp_path)
    assert done.returncode == 64
    assert "--precision" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.compiled
@pytest.mark.parametrize("target", ["wang2004", str(TOUR_LAW)])
def test_float32_controller_rounds_like_float32(target, c_compiler_available):
    loop = load_case(target).loop
    single = single_precision_functions(loop)
    double = loop_functions(loop)
    rng = np.random.default_rng(7)
    p = np.asarray(loop.parameter_vector(), dtype=float)
    worst, scale = 0.0, 0.0
    for _ in range(200):
        x = np.asarray(loop.initial_state, dtype=float) + rng.normal(scale=0.5, size=len(loop.states))
        t = float(rng.uniform(0, 2))
        (v32,) = single["controller"](t, x, p)
        # the double controller at the float32-rounded inputs: what the float32 C computes, exactly rounded
        inputs = [np.float32(t).astype(float), x.astype(np.float32).astype(float), p.astype(np.float32).astype(float)]
        (v64,) = evaluate(double.controller, *inputs)
        assert np.float32(v32[0]) == v32[0]  # a float32 value, widened
        worst, scale = max(worst, abs(v32[0] - v64[0, 0])), max(scale, abs(v64[0, 0]))
    assert 0 < worst <= FLOAT32_RELATIVE * scale


@pytest.fixture(scope="module")
def c_compiler_available():
    from dzsym.codegen.build import find_c_compiler
    if find_c_compiler() is None:
        pytest.skip("no C compiler on this machine")


@pytest.mark.compiled
@pytest.mark.simulation
def test_float32_loop_on_the_tours_law_keeps_every_property(c_compiler_available):
    case = load_case(str(TOUR_LAW))
    check = check_sampled(case, period=case.horizons.dt, precision="single", t_final=0.5)
    assert check.outcome == HOLDS, [str(r) for r in check.results.values()]
    assert all(r.outcome == HOLDS for r in check.reference.values())
    difference = check.command
    assert 0 < difference.at_same_state <= FLOAT32_RELATIVE * difference.scale
    assert difference.along_run >= difference.at_same_state * 0.5  # the loops drift, never by less than rounding
    assert check.skipped == ("rate",)


@pytest.mark.compiled
@pytest.mark.simulation
def test_float32_loop_on_a_bundled_law_gives_the_float64_verdicts(c_compiler_available):
    case = load_case("wang2004")
    check = check_sampled(case, period=1e-4, precision="single", t_final=0.1)
    difference = check.command
    assert 0 < difference.at_same_state <= FLOAT32_RELATIVE * difference.scale
    assert {k: r.outcome for k, r in check.results.items()} == {k: r.outcome for k, r in check.reference.items()}


@pytest.mark.compiled
@pytest.mark.simulation
def test_simulate_precision_single_prints_the_command_difference(tmp_path, c_compiler_available):
    done = _dzsym("simulate", str(TOUR_LAW), "--precision", "single", "--t-final", "0.2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "controller in float32 C, plant in double" in done.stdout
    assert "command float32 - float64:" in done.stdout
    assert "float64 controller at the same period: bounded holds" in done.stdout


@pytest.mark.compiled
@pytest.mark.simulation
def test_sweep_precision_single_keeps_its_worst_command_error_with_a_replay(tmp_path, c_compiler_available):
    done = _dzsym("sweep", str(TOUR_LAW), "--samples", "2", "--sample-period", "1e-4", "--precision", "single",
                  "--t-final", "0.1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    at = next(i for i, line in enumerate(lines) if line.strip().startswith("worst float32 command"))
    error = lines[at].split("command float32 - float64: ", 1)[1].split(" at the same state")[0]
    replay = lines[at + 1].split("replay: ", 1)[1]
    assert replay.endswith("--sample-period 0.0001 --precision single")
    again = _dzsym(*replay.split()[1:], cwd=tmp_path)
    assert again.returncode == 0 and f"command float32 - float64: {error} at the same state" in again.stdout
