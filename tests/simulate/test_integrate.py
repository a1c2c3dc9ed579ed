"""Unit tests of :func:`dzsym.simulate.integrate.simulate` and :class:`Trajectory`."""

from __future__ import annotations

import numpy as np
import pytest

from dzsym.errors import ModelError, SimulationError
from dzsym.load import load_case
from dzsym.simulate import integrate
from dzsym.simulate.integrate import Trajectory, simulate

pytestmark = pytest.mark.simulation


@pytest.fixture(scope="module")
def law_w():
    return load_case("wang2004").loop


@pytest.fixture(scope="module")
def law_s():
    return load_case("sato2005").loop


@pytest.fixture(scope="module")
def theorem_1():
    return load_case("jasim_t1").loop


def test_trajectory_holds_every_state_and_output(law_w):
    run = simulate(law_w, t_final=0.1, dt=1e-4, decimation=10, compiled=False)
    assert isinstance(run, Trajectory)
    assert run.t.shape == (101,)
    assert np.isclose(run.t[-1], 0.1)
    for name in [str(s) for s in law_w.states] + list(law_w.outputs):
        assert run[name].shape == run.t.shape
    assert run["x_1"][0] == -2.5 and run["x_2"][0] == 3.5
    np.testing.assert_allclose(run["x_tilde_1"], run["x_1"] - 2.5 * np.sin(run.t), atol=1e-12)
    with pytest.raises(KeyError, match="no signal 'nope'"):
        run["nope"]


def test_decimation_does_not_change_the_samples(law_w):
    fine = simulate(law_w, t_final=0.05, dt=1e-4, compiled=False)
    coarse = simulate(law_w, t_final=0.05, dt=1e-4, decimation=50, compiled=False)
    np.testing.assert_allclose(coarse["x_2"], fine["x_2"][::50], rtol=1e-12)


def test_chunking_does_not_change_the_result(law_w, monkeypatch):
    whole = simulate(law_w, t_final=0.05, dt=1e-4, compiled=False)
    monkeypatch.setattr(integrate, "CHUNK_STEPS", 64)
    chunked = simulate(law_w, t_final=0.05, dt=1e-4, compiled=False)
    np.testing.assert_allclose(chunked["V"], whole["V"], rtol=1e-12)


def test_rk4_converges_at_fourth_order_on_a_smooth_stretch(law_s):
    # Law S near the reference (no dead-zone crossing for a short run): error ~ dt^4.
    start = {"x_1": 0.0, "x_2": 2.5 + 0.2}
    ref = simulate(law_s, t_final=0.02, dt=2.5e-5, compiled=False, initial_state=start)["x_2"][-1]
    errors = [abs(simulate(law_s, t_final=0.02, dt=dt, compiled=False, initial_state=start)["x_2"][-1] - ref)
              for dt in (1e-3, 5e-4)]
    assert errors[1] < errors[0] / 8


def test_cvodes_agrees_with_rk4_for_law_s(law_s):
    rk4 = simulate(law_s, t_final=0.5, dt=1e-5, decimation=100, compiled=False)
    cvodes = simulate(law_s, t_final=0.5, dt=1e-3, method="cvodes", tolerance=1e-10)
    np.testing.assert_allclose(cvodes["x_1"], rk4["x_1"], atol=1e-5)


def test_cvodes_refuses_projected_estimates(theorem_1):
    with pytest.raises(ModelError, match="cannot project"):
        simulate(theorem_1, t_final=0.1, dt=1e-3, method="cvodes")


def test_projection_is_exact(theorem_1):
    run = simulate(theorem_1, t_final=1.0, dt=1e-4, compiled=False, parameters={"Phi_max": 1.15})
    assert run["Phihat"].max() <= 1.15
    assert np.isclose(run["Phihat"].max(), 1.15)  # it does reach the edge and stays there


def test_blow_up_names_the_signal_and_the_time(law_w):
    with pytest.raises(SimulationError, match=r"signal 'x_2' = .* exceeds its bound 5 at t = 0\.0"):
        simulate(law_w, t_final=0.2, dt=1e-4, compiled=False, limits={"x_2": 5.0})


def test_a_nan_parameter_is_refused_before_the_run(law_w):
    with pytest.raises(ModelError, match="parameter a_1=nan must be a finite number"):
        simulate(law_w, t_final=0.01, dt=1e-4, compiled=False, parameters={"a_1": float("nan")})


def test_nan_stops_the_run(law_w):
    # exp(1000) overflows in the regressor (1 - e^-x)/(1 + e^-x): inf/inf is NaN from the first step.
    with pytest.raises(SimulationError, match="is NaN at t = "):
        simulate(law_w, t_final=0.01, dt=1e-4, compiled=False, initial_state={"x_1": -1000.0})


def test_too_large_a_step_is_caught_as_a_blow_up(law_w):
    with pytest.raises(SimulationError, match=r"reduce the step \(--dt\)"):
        simulate(law_w, t_final=2.0, dt=2e-2, compiled=False)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"t_final": -1.0, "dt": 1e-3}, "t_final=-1.0 must be"),
        ({"t_final": 1.0, "dt": 0.0}, "dt=0.0 must be"),
        ({"t_final": 1.0, "dt": 0.3}, "not a whole number of steps"),
        ({"t_final": 1.0, "dt": 1e-3, "decimation": 0}, "decimation=0"),
        ({"t_final": 1.0, "dt": 1e-3, "decimation": 3}, "not a multiple of decimation=3"),
        ({"t_final": 1.0, "dt": 1e-3, "limits": {"x_9": 1.0}}, "limits names the signal 'x_9'"),
        ({"t_final": 1.0, "dt": 1e-3, "method": "euler"}, "method='euler'"),
        ({"t_final": 1.0, "dt": 1e-3, "parameters": {"zeta": 1.0}}, "no parameter 'zeta'"),
        ({"t_final": 1.0, "dt": 1e-3, "initial_state": [1.0, 2.0]}, "initial_state has 2 entries"),
    ],
)
def test_bad_arguments_are_named(law_w, kwargs, message):
    with pytest.raises(ModelError, match=message):
        simulate(law_w, compiled=False, **kwargs)


def test_initial_estimate_outside_its_set_is_refused(theorem_1):
    with pytest.raises(ModelError, match=r"Phihat\(0\)=3.0 is outside its projection set"):
        simulate(theorem_1, t_final=0.1, dt=1e-3, compiled=False, initial_state={"Phihat": 3.0})


@pytest.mark.compiled
def test_compiled_agrees_with_in_memory(law_w):
    pytest.importorskip("dzsym.codegen.emit", reason="compiled code generation not available")
    from dzsym.codegen.build import find_c_compiler

    if find_c_compiler() is None:
        pytest.skip("no C compiler")
    memory = simulate(law_w, t_final=0.05, dt=1e-4, compiled=False)
    compiled = simulate(law_w, t_final=0.05, dt=1e-4, compiled=True)
    np.testing.assert_allclose(compiled["V"], memory["V"], rtol=1e-12)
