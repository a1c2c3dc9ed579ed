"""A closed loop handed to python-control and back: its simulation and its linearization agree with dzsym's."""

from __future__ import annotations

import casadi
import control
import numpy as np
import pytest

from dzsym.codegen.functions import loop_functions
from dzsym.load import load_case
from dzsym.simulate.integrate import simulate
from dzsym.simulate.python_control import to_iosystem

pytestmark = [pytest.mark.simulation, pytest.mark.compiled]

T_FINAL = 0.2


@pytest.fixture(scope="module")
def law_s():
    return load_case("sato2005").loop


def _states(run, loop):
    return np.vstack([run[str(s)] for s in loop.states])


@pytest.mark.parametrize("params", [{}, {"b_r": 0.6, "m_r": 1.2, "m_l": 1.2}], ids=["defaults", "another dead zone"])
def test_python_controls_simulation_agrees_with_dzsym_simulate(law_s, params):
    system = to_iosystem(law_s)
    assert system.ninputs == 0 and system.nstates == len(law_s.states) and "V" in system.output_labels
    times = np.linspace(0.0, T_FINAL, 201)
    response = control.input_output_response(system, times, initial_state=law_s.initial_state, params=params,
                                             solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-10})
    # dzsym's RK4 at dt and dt/2, sampled at the same times (every 1e-3 s).
    coarse = _states(simulate(law_s, t_final=T_FINAL, dt=1e-4, decimation=10, parameters=params), law_s)
    fine = _states(simulate(law_s, t_final=T_FINAL, dt=5e-5, decimation=20, parameters=params), law_s)
    scale = np.maximum(1.0, np.abs(fine))
    step_halving = np.max(np.abs(coarse - fine) / scale)  # bounds RK4's own error at dt (Richardson)
    gap = np.max(np.abs(response.states - fine) / scale)
    # Both integrate the same generated right-hand side; they must meet within twice RK4's step-halving
    # difference (solve_ivp at 1e-10 adds far less).
    assert 0 < step_halving < 1e-3
    assert gap <= 2 * step_halving, (gap, step_halving)


def test_linearize_matches_casadis_jacobian(law_s):
    system = to_iosystem(law_s)
    x0 = np.array(law_s.initial_state, dtype=float)
    linear = control.linearize(system, x0, 0, t=0.0)
    x = casadi.SX.sym("x", x0.size)
    rhs = loop_functions(law_s).rhs
    jacobian = np.array(casadi.Function("J", [x], [casadi.jacobian(rhs(0.0, x, law_s.parameter_vector()), x)])(x0))
    # python-control differentiates by forward differences with a step of 1e-6: its error is that step
    # times the right-hand side's curvature, far below 1e-5 of the Jacobian's largest entry.
    assert np.max(np.abs(linear.A - jacobian)) <= 1e-5 * np.max(np.abs(jacobian))
    assert linear.A.shape == (x0.size, x0.size) and linear.C.shape[0] == system.noutputs
