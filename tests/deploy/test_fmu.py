"""`dzsym generate --fmu DIR`: an FMI 2.0 co-simulation FMU of a law's controller, validated by fmpy and
closed around the plant with fmpy's FMU2Slave, against dzsym's sampled and continuous runs (docs/DEPLOY.md)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from dzsym.codegen import fmu as fmu_module
from dzsym.codegen.build import find_c_compiler
from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.functions import loop_functions
from dzsym.codegen.monitor import monitor_functions
from dzsym.errors import CodegenError
from dzsym.load import load_case
from dzsym.simulate.integrate import simulate
from dzsym.simulate.sampled import sampled_loop, simulate_sampled
from dzsym.testing.monitor import watch_sampled

REPOSITORY = Path(__file__).resolve().parents[2]
TOUR_LAW = str(REPOSITORY / "docs" / "examples" / "first_order.py")
DZSYM = [sys.executable, "-m", "dzsym.cli"]
LAWS = {"wang2004": "wang2004", "first_order": TOUR_LAW}
#: The FMU runs the law's generated C compiled, dzsym's sampled loop CasADi's virtual machine on the same
#: double expressions: they differ by rounding only (measured: 1e-16 in the states, 2.5e-13 in the command
#: of jasim_t2); 1e-9 of the signals' scale leaves room for the loop to amplify it over a run, and is far
#: below any modelling difference (a wrong sign or parameter moves the command by its own size).
ROUNDING = 1e-9

pytestmark = [pytest.mark.compiled, pytest.mark.simulation]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    if find_c_compiler() is None:
        pytest.skip("no C compiler on this machine")
    folder = tmp_path_factory.mktemp("fmu")
    done = subprocess.run([*DZSYM, "generate", "--fmu", str(folder), *LAWS.values()], check=False,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return {name: folder / f"{name}_fmu.fmu" for name in LAWS}


@pytest.mark.parametrize("name", list(LAWS))
def test_the_fmu_passes_fmpys_validation(fmus, name):
    assert validate_fmu(str(fmus[name])) == []
    description = fmpy.read_model_description(str(fmus[name]))
    assert description.fmiVersion == "2.0" and description.coSimulation is not None
    loop = load_case(LAWS[name]).loop
    split = sampled_loop(loop)
    by_causality = {}
    for variable in description.modelVariables:
        by_causality.setdefault(variable.causality, []).append(variable)
    assert [v.name for v in by_causality["input"]] == list(split.measured)
    design = {v.name: float(v.start) for v in by_causality["parameter"] if not v.name.endswith("_start")}
    defaults = {str(p): float(v) for p, v in zip(loop.parameters, loop.parameter_vector())}
    assert design == {k: defaults[k] for k in split.parameters}  # the design values, and no true plant value
    assert [v.name for v in by_causality["output"]] == ["v", *(str(loop.states[i]) for i in split.controller),
                                                        "monitor_failed", "monitor_alarm"]


def _closed_loop(path, case, *, period, t_final, parameters=None, with_alarms=False):
    """The FMU closed around the plant: fmpy's FMU2Slave as the controller, dzsym's plant step between samples."""
    loop = case.loop
    split = sampled_loop(loop)
    description = fmpy.read_model_description(str(path))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    slave = FMU2Slave(guid=description.guid, unzipDirectory=fmpy.extract(str(path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="controller")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    for name, value in (parameters or {}).items():
        if name in refs:
            slave.setReal([refs[name]], [value])
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    p = np.asarray(loop.parameter_vector(parameters), dtype=float)
    x = np.asarray(loop.initial_state, dtype=float)
    names = [str(s) for s in loop.states]
    measured = [names.index(n) for n in split.measured]
    substeps = max(1, round(period / case.horizons.dt))
    h = period / substeps
    states, commands, alarms = [x.copy()], [], []
    for k in range(round(t_final / period)):
        slave.setReal([refs[names[i]] for i in measured], [float(x[i]) for i in measured])
        v = slave.getReal([refs["v"]])[0]
        slave.doStep(currentCommunicationPoint=k * period, communicationStepSize=period)
        for j in range(substeps):
            (x,) = evaluate(split.plant_step, k * period + j * h, x, p, v, h)
            x = x.ravel()
        x[list(split.controller)] = slave.getReal([refs[names[i]] for i in split.controller])
        states.append(x.copy())
        commands.append(v)
        alarms.append(slave.getReal([refs["monitor_alarm"]])[0])
    slave.terminate()
    slave.freeInstance()
    if with_alarms:
        return np.array(states).T, np.array(commands), substeps, np.array(alarms)
    return np.array(states).T, np.array(commands), substeps


@pytest.mark.parametrize("name, period, t_final", [("first_order", 1e-3, 0.5), ("wang2004", 1e-4, 0.1)])
def test_the_fmu_around_the_plant_is_dzsyms_sampled_loop(fmus, name, period, t_final):
    case = load_case(LAWS[name])
    X, V, substeps = _closed_loop(fmus[name], case, period=period, t_final=t_final)
    run = simulate_sampled(case.loop, t_final=t_final, period=period, substeps=substeps)
    expected = np.vstack([run[str(s)][::substeps] for s in case.loop.states])
    assert np.max(np.abs(X - expected)) <= ROUNDING * np.max(np.abs(expected))
    held = run["v"][::substeps][:-1]
    assert np.max(np.abs(V - held)) <= ROUNDING * np.max(np.abs(held))


def test_the_fmu_around_the_plant_agrees_with_dzsym_simulate_within_the_sampling_error(fmus):
    case = load_case(TOUR_LAW)
    period, t_final = 1e-3, 0.5
    X, _, substeps = _closed_loop(fmus["first_order"], case, period=period, t_final=t_final)
    times = np.arange(X.shape[1]) * period
    continuous = simulate(case.loop, t_final=t_final, dt=period, method="adaptive", rtol=1e-10, atol=1e-12)
    exact = np.vstack([continuous[str(s)] for s in case.loop.states])
    assert np.allclose(continuous.t, times)
    # the sampled loop's error is first order in T (tests/deploy/test_sample_period.py): e(T) ~ 2 |x(T) - x(T/2)|,
    # with a fifth more for the O(T^2) rest
    half = simulate_sampled(case.loop, t_final=t_final, period=period / 2, substeps=max(1, substeps // 2))
    finer = np.vstack([half[str(s)][np.searchsorted(half.t, times - 1e-12)] for s in case.loop.states])
    estimate = 2 * np.max(np.abs(X - finer))
    difference = np.max(np.abs(X - exact))
    assert 0 < difference <= 1.2 * estimate


def test_the_design_values_are_parameters_of_the_fmu(fmus):
    case = load_case(TOUR_LAW)
    loop = case.loop
    changed = {"k_d": 7.5, "epsilon": 0.02}
    _, V, _ = _closed_loop(fmus["first_order"], case, period=1e-3, t_final=1e-3, parameters=changed)
    (v0,) = evaluate(loop_functions(loop).controller, 0.0, np.asarray(loop.initial_state, float),
                     np.asarray(loop.parameter_vector(changed), float))
    assert V[0] == pytest.approx(float(v0[0, 0]), rel=1e-12)
    _, V_default, _ = _closed_loop(fmus["first_order"], case, period=1e-3, t_final=1e-3)
    assert abs(V[0] - V_default[0]) > 0.1


def test_fmpys_own_master_simulates_the_fmu(fmus):
    result = fmpy.simulate_fmu(str(fmus["first_order"]), stop_time=0.01, step_size=1e-3, output=["v", "thetahat"])
    assert np.all(np.isfinite(result["v"])) and result["time"][-1] == pytest.approx(0.01)
    loop = load_case(TOUR_LAW).loop
    (v0,) = evaluate(loop_functions(loop).controller, 0.0, np.asarray(loop.initial_state, float),
                     np.asarray(loop.parameter_vector(), float))
    assert result["v"][0] == pytest.approx(float(v0[0, 0]), rel=1e-12)


@pytest.mark.parametrize("extra, message", [(("--check",), "neither --check nor --output"),
                                            (("--precision", "single"), "double precision only")])
def test_bad_fmu_options_are_refused_in_one_line(tmp_path, extra, message):
    done = subprocess.run([*DZSYM, "generate", "--fmu", str(tmp_path), *extra, "wang2004"], check=False,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 64 and message in done.stderr and "Traceback" not in done.stderr


def test_without_fmpy_the_headers_are_asked_for_in_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "fmpy", None)
    with pytest.raises(CodegenError, match="pip install fmpy"):
        fmu_module.fmi_headers()


def test_the_fmus_monitor_is_the_generated_monitor(fmus):
    """The FMU's monitor outputs: silent on the law's own draw, and on a dead zone below its slope bounds the
    same first alarm, at the same sample, as dzsym's monitor along the same sampled loop."""
    case = load_case(TOUR_LAW)
    period, t_final = 0.01, 1.0
    *_, alarms = _closed_loop(fmus["first_order"], case, period=period, t_final=t_final, with_alarms=True)
    assert not alarms.any()
    outside = {"m_r": 0.2, "m_l": 0.2}
    *_, alarms = _closed_loop(fmus["first_order"], case, period=period, t_final=t_final, parameters=outside,
                              with_alarms=True)
    run = simulate_sampled(case.loop, t_final=t_final, period=period, substeps=round(period / case.horizons.dt),
                           parameters=outside)
    watched = watch_sampled(case, run)
    assert watched.fired and alarms[-1] > 0
    first = int(np.flatnonzero(alarms)[0])  # the step whose start sample fired
    assert first * period == pytest.approx(watched.first_alarm[0])
    assert monitor_functions(case).conditions[int(alarms[-1]) - 1] == watched.first_alarm[1]
