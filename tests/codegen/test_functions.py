"""LoopFunctions: names, the RK4 step and its projection clip, trajectories through mapaccum."""

from __future__ import annotations

import numpy as np
import pytest

from dzsym.codegen.functions import FUNCTION_KINDS
from dzsym.errors import CodegenError


def test_functions_have_the_documented_inputs_and_outputs(in_memory):
    io = {"rhs": (["t", "x", "p"], ["xdot"]), "outputs": (["t", "x", "p"], ["y"]),
          "controller": (["t", "x", "p"], ["v"]), "observer": (["t", "x", "p"], ["zhat_dot"]),
          "adaptation": (["t", "x", "p"], ["estimates_dot"]), "dead_zone": (["v", "p"], ["u"]),
          "rk4_step": (["t", "x", "p", "dt"], ["x_next"])}
    for name, functions in in_memory.items():
        for kind in FUNCTION_KINDS:
            function = getattr(functions, kind)
            if function is None:
                assert kind == "observer" and not functions.loop.laws.get("observer"), name
                continue
            assert (function.name_in(), function.name_out()) == io[kind], (name, kind)
            assert function.name() == f"{name}_{kind}"
        assert functions.output_names == tuple(functions.loop.outputs)
        assert functions.outputs.numel_out(0) == len(functions.output_names)


def _rk4(rhs, t, x, p, dt):
    k1 = np.asarray(rhs(t, x, p)).ravel()
    k2 = np.asarray(rhs(t + dt / 2, x + dt / 2 * k1, p)).ravel()
    k3 = np.asarray(rhs(t + dt / 2, x + dt / 2 * k2, p)).ravel()
    k4 = np.asarray(rhs(t + dt, x + dt * k3, p)).ravel()
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_rk4_step_is_classical_rk4_inside_the_sets(in_memory):
    for functions in in_memory.values():
        loop = functions.loop
        x, p = np.array(loop.initial_state, dtype=float), loop.parameter_vector()
        expected = _rk4(functions.rhs, 0.2, x, p, 1e-3)
        np.testing.assert_allclose(np.asarray(functions.rk4_step(0.2, x, p, 1e-3)).ravel(), expected,
                                   rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("name", ["jasim_t1", "jasim_t2"])
def test_rk4_step_never_leaves_a_projection_set(in_memory, name):
    functions = in_memory[name]
    loop = functions.loop
    p = np.array(loop.parameter_vector())
    rng = np.random.default_rng(7)
    clipped_somewhere = False
    for _ in range(20):
        x = np.array(loop.initial_state, dtype=float) + rng.uniform(-2, 2, len(loop.states))
        bounds = {}
        for estimate, (lower, upper) in loop.projection.items():
            i = loop.states.index(estimate)
            bounds[i] = (p[loop.parameters.index(lower)], p[loop.parameters.index(upper)])
            x[i] = bounds[i][1] - rng.uniform(0, 1e-6) * (bounds[i][1] - bounds[i][0])
        unclipped = _rk4(functions.rhs, 1.0, x, p, 0.05)
        stepped = np.asarray(functions.rk4_step(1.0, x, p, 0.05)).ravel()
        for i, (lo, hi) in bounds.items():
            assert lo <= stepped[i] <= hi
            clipped_somewhere |= unclipped[i] > hi
            if lo <= unclipped[i] <= hi:
                assert stepped[i] == pytest.approx(unclipped[i], rel=1e-13)
    assert clipped_somewhere, "no step overshot its set: the clip was not exercised"


def test_trajectory_equals_repeated_steps_and_decimates(in_memory):
    functions = in_memory["jasim_t2"]
    loop = functions.loop
    x0, p, dt, t0 = np.array(loop.initial_state, dtype=float), loop.parameter_vector(), 1e-3, 0.25
    states = [x0]
    for k in range(23):
        states.append(np.asarray(functions.rk4_step(t0 + k * dt, states[-1], p, dt)).ravel())
    x_final, X = functions.trajectory(23, 5)(t0, x0, p, dt)
    assert X.shape == (len(loop.states), 4)
    np.testing.assert_allclose(np.asarray(x_final).ravel(), states[23], rtol=1e-14, atol=1e-15)
    for j in range(4):
        np.testing.assert_allclose(np.asarray(X[:, j]).ravel(), states[5 * (j + 1)], rtol=1e-14, atol=1e-15)
    assert functions.trajectory(23, 5) is functions.trajectory(23, 5)
    assert functions.trajectory(23, 5).name_in() == ["t0", "x0", "p", "dt"]


@pytest.mark.parametrize("n_steps, decimation", [(0, 1), (10, 0), (10, 11), (2.5, 1), (True, 1)])
def test_trajectory_refuses_bad_sizes(in_memory, n_steps, decimation):
    with pytest.raises(CodegenError, match="n_steps|decimation"):
        in_memory["wang2004"].trajectory(n_steps, decimation)
