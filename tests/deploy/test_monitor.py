"""The runtime monitor generated from the proof: silent on good draws, firing when the plant leaves the model.

The tour's law, with its declared ranges of the true plant parameters (``a`` in [1, 2], ``b`` in
[1.5, 2.5]: the declaration the monitor needs, docs/DEPLOY.md), sampled at ``T = 0.01 s`` (below its
largest period, 0.125 s).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import casadi
import numpy as np
import pytest

from dzsym.codegen.build import compile_shared_library
from dzsym.codegen.monitor import monitor_functions
from dzsym.errors import DerivationError, ModelError
from dzsym.load import load_case
from dzsym.simulate.sampled import simulate_sampled
from dzsym.sweep.search import DrawSpace
from dzsym.testing.monitor import compiled_monitor, out_of_model_runs, watch_sampled, with_input_disturbance
from dzsym.testing.sampled import check_sampled, substeps_for

pytestmark = [pytest.mark.compiled, pytest.mark.simulation]

TOUR = Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py"
GENERATED = Path(__file__).resolve().parents[2] / "generated"
PERIOD, HORIZON = 0.01, 5.0


@pytest.fixture(scope="module")
def case():
    return load_case(str(TOUR))


def _run(case, loop=None, **parameters):
    return simulate_sampled(loop or case.loop, t_final=HORIZON, period=PERIOD, substeps=substeps_for(case, PERIOD),
                            parameters=parameters)


def test_monitor_is_read_off_the_declaration(case):
    monitor = monitor_functions(case)
    assert monitor.conditions[0] == "dissipation"
    assert {c.split(":")[0] for c in monitor.conditions} == {"dissipation", "bounded"}
    assert monitor.unknowns["a"] == (1.0, 2.0) and monitor.unknowns["m_r"] == tuple(map(float, case.bounds.m))
    assert monitor.measured == ("x",) and monitor.controller == ("thetahat", "phihat")


def test_monitor_needs_the_true_parameters_ranges(case):
    bare = replace(case, parameter_ranges={})
    with pytest.raises(ModelError, match=r"reads \['a', 'b'\].*parameter_ranges=\{'a': \(low, high\), 'b'"):
        monitor_functions(bare)


def test_a_range_must_hold_the_true_value(case):
    with pytest.raises(DerivationError, match=r"parameter_ranges\['a'\].*true value 1.5"):
        replace(case, parameter_ranges={"a": (2.0, 3.0)})


def test_silent_on_every_good_draw_of_a_sweep(case):
    space = DrawSpace(case)
    rng = np.random.default_rng(0)
    for index in range(8):
        draw = space.to_draw(space.random(rng), index)
        check = check_sampled(case, period=PERIOD, parameters=draw.parameters, initial_state=draw.initial_state,
                              t_final=HORIZON)
        assert all(r.holds for r in check.results.values()), draw  # the sampled loop keeps the proof here
        watched = watch_sampled(case, check.run)
        assert not watched.fired, (draw, str(watched))
        assert watched.samples == round(HORIZON / PERIOD) - 1


def test_fires_when_the_dead_zone_leaves_its_bounds(case):
    assert case.bounds.m[0] > 0.3
    watched = watch_sampled(case, _run(case, m_r=0.3, m_l=0.3))
    assert watched.fired and watched.first_alarm[1] == "dissipation", str(watched)
    wide = watch_sampled(case, _run(case, b_r=3.0, b_l=-3.0))  # |d| up to 3 m, rho = 0.6
    assert wide.fired, str(wide)


def test_fires_when_the_disturbance_exceeds_rho(case):
    """An input disturbance ``w`` the declaration does not allow: ``u = D(v) + w``, ``|d + w| > rho``."""
    disturbed = with_input_disturbance(case.loop)
    rho = case.hypothesis_values["rho"]
    quiet = watch_sampled(case, _run(case, disturbed, w_disturbance=0.0))
    assert not quiet.fired, str(quiet)
    loud = watch_sampled(case, _run(case, disturbed, w_disturbance=3 * rho))
    assert loud.fired, str(loud)


def test_compiled_monitor_matches_casadi(case):
    """The generated C (what watch_sampled runs) and CasADi's own evaluation of the monitor agree sample by sample."""
    monitor, start, step = compiled_monitor(case)
    run = _run(case, b_r=3.0, b_l=-3.0)
    n = substeps_for(case, PERIOD)
    q = [run.parameters[name] for name in monitor.parameters]

    def inputs(k):
        return (run.t[k], [run["x"][k]], [run["thetahat"][k], run["phihat"][k]], q, run["v"][k])

    mem_c, mem_vm = start(*inputs(0)), monitor.start(*inputs(0))
    for k in range(n, 60 * n, n):
        mem_c, margin_c, failed_c = step(mem_c, *inputs(k))
        mem_vm, margin_vm, failed_vm = monitor.step(mem_vm, *inputs(k))
        c, vm = np.asarray(margin_c, dtype=float), np.asarray(margin_vm, dtype=float)
        assert np.allclose(c, vm, rtol=1e-12, atol=1e-12) and float(failed_c) == float(failed_vm)
    assert float(failed_c) > 0  # the wide dead zone has fired by then: the comparison covers an alarm


def test_the_out_of_model_runs_each_fire(case):
    runs = out_of_model_runs(case)
    assert set(runs) == {"slope", "break points", "disturbance"}
    for label, (loop, parameters) in runs.items():
        watched = watch_sampled(case, _run(case, loop, **parameters))
        assert watched.fired, (label, str(watched))


@pytest.mark.parametrize("name", ["wang2004", "jasim_t2"])
def test_the_generated_c_library_holds_the_monitor(tmp_path, name):
    """generated/<law>/<law>.c, compiled as a user would, gives the monitor's margins (rounding apart)."""
    case = load_case(name)
    monitor = monitor_functions(case)
    manifest = json.loads((GENERATED / name / "manifest.json").read_text())
    assert manifest["monitor"]["conditions"] == list(monitor.conditions)
    library = compile_shared_library(GENERATED / name / f"{name}.c", tmp_path / f"{name}.so")
    start, step = (casadi.external(f.name(), str(library)) for f in (monitor.start, monitor.step))
    rng = np.random.default_rng(1)
    loop = case.loop
    values = dict(zip(map(str, loop.states), loop.initial_state))
    q = [float(loop.parameter_vector()[[str(p) for p in loop.parameters].index(n)]) for n in monitor.parameters]
    y0 = [values[n] for n in monitor.measured]
    xi0 = [values[n] for n in monitor.controller]
    mems = [start(0.0, y0, xi0, q, 1.0), monitor.start(0.0, y0, xi0, q, 1.0)]
    for k in range(1, 20):
        y = np.asarray(y0) + 0.05 * k * rng.standard_normal(len(y0))
        xi = np.asarray(xi0) + 1e-3 * k * rng.standard_normal(len(xi0))
        (mem_c, margin_c, _), (mem_vm, margin_vm, _) = (f(m, 1e-3 * k, y, xi, q, 1.0 + k) for f, m in
                                                        zip((step, monitor.step), mems))
        mems = [mem_c, mem_vm]
        c, vm = np.asarray(margin_c, dtype=float), np.asarray(margin_vm, dtype=float)
        assert np.allclose(c, vm, rtol=1e-12, atol=1e-12 * max(1.0, float(np.max(np.abs(vm)))))
