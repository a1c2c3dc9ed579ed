"""A sample period: the controller sampled at T with a zero-order hold (and a delay of one sample), the
plant integrated between samples (dzsym.simulate.sampled, docs/DEPLOY.md)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dzsym.load import load_case
from dzsym.simulate.integrate import simulate
from dzsym.simulate.sampled import sampled_loop, simulate_sampled
from dzsym.testing.properties import HOLDS, VIOLATED
from dzsym.testing.sampled import check_sampled, largest_period

REPOSITORY = Path(__file__).resolve().parents[2]
TOUR_LAW = str(REPOSITORY / "docs" / "examples" / "first_order.py")
DZSYM = [sys.executable, "-m", "dzsym.cli"]

pytestmark = pytest.mark.simulation


@pytest.fixture(scope="module")
def tour():
    return load_case(TOUR_LAW)


@pytest.fixture(scope="module")
def continuous(tour):
    """The continuous loop at tolerances far below the sampled runs' O(T) error (1e-10 against ~1e-3)."""
    return simulate(tour.loop, t_final=1.0, dt=1e-2, method="adaptive", rtol=1e-10, atol=1e-12)


def _at(run, times):
    return np.vstack([run[n][np.searchsorted(run.t, times - 1e-12)] for n in run.state_names])


@pytest.mark.parametrize("delay", [False, True])
def test_as_t_goes_to_zero_the_sampled_loop_is_the_continuous_one(tour, continuous, delay):
    exact = np.vstack([continuous[n] for n in continuous.state_names])
    runs = {T: _at(simulate_sampled(tour.loop, t_final=1.0, period=T, substeps=round(T / 1e-4), delay=delay),
                   continuous.t) for T in (2e-3, 1e-3)}
    errors = {T: float(np.max(np.abs(X - exact))) for T, X in runs.items()}
    # hold and Euler are first order: halving T halves the difference (measured 2.007 and 2.015)
    assert 1.8 <= errors[2e-3] / errors[1e-3] <= 2.2
    # and nothing else is left: the Richardson extrapolation 2 x(T/2) - x(T) removes the O(T) term, leaving
    # O(T^2) and the integration error, under a twentieth of the sampled run's own difference
    extrapolated = 2 * runs[1e-3] - runs[2e-3]
    assert float(np.max(np.abs(extrapolated - exact))) <= errors[1e-3] / 20


def test_a_small_period_keeps_the_properties_that_a_large_one_breaks(tour):
    small = check_sampled(tour, period=0.05)
    assert small.outcome == HOLDS, [str(r) for r in small.results.values()]
    large = check_sampled(tour, period=0.2)
    broken = {name for name, r in large.results.items() if r.outcome == VIOLATED}
    assert {"lyapunov", "dissipation", "energy"} <= broken
    for name in broken:  # each beyond its numerical tolerance, not within it
        assert -large.results[name].margin > large.results[name].tolerance


def test_a_delay_of_one_sample_breaks_what_the_hold_alone_keeps(tour):
    assert check_sampled(tour, period=0.1).outcome == HOLDS
    delayed = check_sampled(tour, period=0.1, delay=True)
    assert delayed.results["lyapunov"].outcome == VIOLATED


def test_the_split_reads_the_measured_states_and_design_values():
    split = sampled_loop(load_case("jasim_t1").loop)
    assert split.measured == ("q", "qdot")  # z_1, z_2 are the plant's unmeasured states
    assert "Phi_min" in split.parameters and "b_r" not in split.parameters  # the projection's edges, no true dead zone


def test_the_held_command_is_constant_between_samples(tour):
    run = simulate_sampled(tour.loop, t_final=0.1, period=0.01, substeps=10)
    held = run["v"][:-1].reshape(-1, 10)
    assert np.all(held == held[:, :1])
    assert np.ptp(held[:, 0]) > 0


def _dzsym(*args, tmp_path):
    return subprocess.run([*DZSYM, *args], check=False, capture_output=True, text=True, cwd=tmp_path, timeout=600)


def test_sweep_sample_period_replays_its_worst_draw(tmp_path):
    done = _dzsym("sweep", TOUR_LAW, "--samples", "2", "--sample-period", "0.1", "--delay", tmp_path=tmp_path)
    assert done.returncode == 1, done.stderr  # the delay at T = 0.1 breaks the tour's law
    lines = done.stdout.splitlines()
    # each property's line is followed by its worst draw's replay line
    at = next(i for i, line in enumerate(lines) if line.strip().startswith("lyapunov: VIOLATED"))
    replay = lines[at + 1].split("replay: ", 1)[1]
    assert replay.endswith("--sample-period 0.1 --delay")
    again = _dzsym(*replay.split()[1:], tmp_path=tmp_path)
    assert again.returncode == 1 and "lyapunov: VIOLATED" in again.stdout


@pytest.mark.parametrize("args, message", [
    (("simulate", "wang2004", "--delay"), "--delay needs --sample-period"),
    (("simulate", "wang2004", "--sample-period", "0"), "--sample-period 0.0 must be a finite number > 0"),
    (("simulate", "wang2004", "--sample-period", "0.3", "--t-final", "1"), "whole number of sample periods"),
    (("sweep", "wang2004", "--sample-period", "0.01", "--store", "s.sweep"), "cannot be combined"),
    (("sweep", "wang2004", "--delay"), "--delay needs --sample-period"),
])
def test_bad_sampling_options_are_refused_in_one_line(tmp_path, args, message):
    done = _dzsym(*args, tmp_path=tmp_path)
    assert done.returncode == 64 and message in done.stderr and "Traceback" not in done.stderr


def test_the_largest_period_keeps_every_property_and_the_next_breaks_one(tour):
    found = largest_period(tour, resolution=0.1)
    assert found.kept is not None and found.broken is not None
    assert found.kept < found.broken
    counts = (round(found.t_final / found.kept), round(found.t_final / found.broken))  # periods in the horizon
    assert found.broken / found.kept <= 1.1 or counts[0] - counts[1] == 1  # within the resolution, or adjacent
    assert check_sampled(tour, period=found.kept).outcome == HOLDS
    again = check_sampled(tour, period=found.broken)
    assert {name for name, r in again.results.items() if not r.holds} == set(found.broken_by)
