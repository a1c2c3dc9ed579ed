"""evaluate() (Function.buffer into NumPy), the dead zone bound to the command, and compiled trajectories."""

from __future__ import annotations

import casadi
import numpy as np
import pytest
import sympy as sp

from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.errors import CodegenError, UnsupportedExpressionError


def _start(loop):
    return np.array(loop.initial_state, dtype=float), np.array(loop.parameter_vector(), dtype=float)


def test_evaluate_equals_a_plain_call_and_keeps_shapes(in_memory):
    functions = in_memory["jasim_t2"]
    x0, p = _start(functions.loop)
    trajectory = functions.trajectory(23, 5)
    x_final, X = evaluate(trajectory, 0.25, x0, p, 1e-3)
    expected_final, expected_X = trajectory(0.25, x0, p, 1e-3)
    assert x_final.shape == (len(x0), 1) and X.shape == (len(x0), 4)
    assert np.array_equal(x_final, np.asarray(expected_final)) and np.array_equal(X, np.asarray(expected_X))


def test_evaluate_broadcasts_a_scalar_and_refuses_wrong_sizes(in_memory):
    functions = in_memory["wang2004"]
    x0, p = _start(functions.loop)
    mapped = functions.outputs.map(3)
    (Y,) = evaluate(mapped, np.array([0.0, 0.1, 0.2]), np.tile(x0[:, None], (1, 3)), np.tile(p[:, None], (1, 3)))
    assert np.array_equal(Y, np.asarray(mapped(np.array([[0.0, 0.1, 0.2]]), np.tile(x0[:, None], (1, 3)),
                                                np.tile(p[:, None], (1, 3)))))
    (xdot,) = evaluate(functions.rhs, 0.0, x0, p)
    assert np.array_equal(xdot, np.asarray(functions.rhs(0.0, x0, p)))
    with pytest.raises(CodegenError, match="'x' has 2 entries"):
        evaluate(functions.rhs, 0.0, x0[:2], p)
    with pytest.raises(CodegenError, match="takes 3 inputs"):
        evaluate(functions.rhs, 0.0, x0)


def test_the_dead_zone_is_applied_to_the_command_computed_once(in_memory):
    for functions in in_memory.values():
        loop = functions.loop
        x0, p = _start(loop)
        # The rhs holds D(v) with v written out; its SX applies the dead-zone Function to v's SX.
        v = float(functions.controller(0.3, x0, p))
        u = float(functions.dead_zone(v, p))
        y = np.asarray(functions.outputs(0.3, x0, p)).ravel()
        assert y[list(loop.outputs).index("u")] == u


def test_bind_seeds_the_translation_cache_and_checks_its_arguments():
    x = sp.Symbol("x")
    X = casadi.SX.sym("X")
    translator = CasadiTranslator({x: X})
    shared = casadi.sin(X)
    translator.bind(sp.sin(x) + 1, shared)
    assert translator.translate(sp.sin(x) + 1) is shared
    with pytest.raises(UnsupportedExpressionError, match="bind"):
        translator.bind(1.0, shared)
    with pytest.raises(UnsupportedExpressionError, match="scalar"):
        translator.bind(x, casadi.SX.sym("Y", 2))


def test_trajectory_work_memory_does_not_grow_with_the_steps(in_memory):
    functions = in_memory["sato2005"]
    small, large = functions.trajectory(1_000, 1_000), functions.trajectory(1_000_000, 1_000_000)
    assert large.sz_w() < 2 * small.sz_w() + 100
    # Stored samples cost about twice their size (the samples and the output), not one copy per step.
    full = functions.trajectory(100_000, 1)
    assert full.sz_w() < 3 * 100_000 * len(functions.loop.states)


@pytest.mark.compiled
def test_compiled_trajectory_is_c_and_matches_in_memory(compiled, in_memory):
    for name in ("sato2005", "jasim_t2"):
        x0, p = _start(in_memory[name].loop)
        compiled_trajectory = compiled[name].trajectory(230, 10)
        assert compiled_trajectory.is_a("External")
        assert compiled_trajectory.name_in() == ["t0", "x0", "p", "dt"]
        got = evaluate(compiled_trajectory, 0.5, x0, p, 1e-3)
        expected = evaluate(in_memory[name].trajectory(230, 10), 0.5, x0, p, 1e-3)
        for a, b in zip(got, expected):
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-14)
