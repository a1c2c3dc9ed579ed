"""The compiled adaptive integrator (``simulate(method="adaptive")``): accuracy, projection, events,
sliding, blow-ups, and the same property verdicts as RK4 on every bundled law.

No timings here: speed is measured, as ratios, by ``dzsym bench``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from dzsym.codegen import adaptive, build
from dzsym.codegen.adaptive import switching_surfaces
from dzsym.derive.closed_loop import ClosedLoop
from dzsym.errors import IntegratorStalled, ModelError, SimulationError
from dzsym.load import load_case, load_cases
from dzsym.simulate.integrate import simulate
from dzsym.testing import properties
from dzsym.testing.properties import HOLDS, check_case, check_draw, step_budget
from dzsym.testing.running import watch_for

pytestmark = [pytest.mark.simulation, pytest.mark.compiled]


def toy_loop(name, rates, x0, parameters):
    """A closed loop with the given rates (no dead zone: ``u = v``); its one output is the first state."""
    t, v = sp.Symbol("t", real=True), sp.Symbol("v", real=True)
    states = tuple(rates)
    return ClosedLoop(
        name=name, time=t, states=states, rhs=tuple(rates.values()), parameters=tuple(parameters),
        defaults=dict(parameters), initial_state=tuple(x0), outputs={"y": states[0]},
        laws={"controller": {"v": sp.Integer(0)}, "adaptation": {states[-1]: rates[states[-1]]}},
        command=v, dead_zone=v,
    )


X, THETA = sp.symbols("x theta", real=True)
C = sp.Symbol("c", positive=True)


@pytest.fixture(scope="module")
def crossing():
    """x' = 1 (x(t) = t) and theta' = 0 before x = c, 1 after: theta(t) = max(0, t - c)."""
    return toy_loop("toy_crossing", {X: sp.Integer(1), THETA: sp.Piecewise((0, X < C), (1, True))}, (0.0, 0.0),
                    {C: 0.3})


def _same_surface(g, h, symbols, rng) -> bool:
    """g = h or g = -h, checked at three random points (exact symbolic comparison is too slow here)."""
    for sign in (1, -1):
        values = [float((g - sign * h).xreplace({s: rng.uniform(0.1, 2.0) for s in symbols})) for _ in range(3)]
        if max(abs(v) for v in values) < 1e-9:
            return True
    return False


def test_switching_surfaces_of_theorem_2_are_read_off_its_rhs():
    loop = load_case("jasim_t2").loop
    surfaces = [g for _, g in switching_surfaces(loop)]
    symbols = set(loop.states) | set(loop.parameters) | {loop.time}
    assert all(g.free_symbols <= symbols for g in surfaces)
    rng = np.random.default_rng(0)
    s = loop.outputs["s"]
    eps = next(p for p in loop.parameters if str(p) == "epsilon")
    expected = {"|s| = eps (sat)": s / eps - 1, "|s| = -eps (sat)": s / eps + 1}
    for estimate, (lower, upper) in loop.projection.items():
        expected[f"upper edge of {estimate}"] = upper - estimate
        expected[f"lower edge of {estimate}"] = estimate - lower
    for what, target in expected.items():
        assert any(_same_surface(g, target, symbols, rng) for g in surfaces), what
    labels = [label for label, _ in switching_surfaces(loop)]
    assert any(label.startswith("sign: ") for label in labels), "s_eps = 0 (sgn(s_eps)) is a surface"
    assert len(surfaces) == len(set(surfaces))


def test_the_crossing_time_of_a_known_surface_is_located_within_the_event_tolerance(crossing):
    event_tol = 1e-10
    run = simulate(crossing, t_final=1.0, dt=0.1, method="adaptive", rtol=1e-6, atol=1e-8,
                   adaptive_options={"event_tol": event_tol})
    located = run.metadata["adaptive"]["crossings"]
    assert [label for _, label in located] == ["Piecewise condition c - x = 0"]
    (t_event, _), = located
    assert 0.3 <= t_event <= 0.3 + event_tol + 1e-15  # just past the crossing, within the bracket's width
    # theta(1) = 1 - c: the restart at the crossing leaves only the error of the bracket (the stepping
    # is exact for these linear pieces), where a blind step across the switch would be off by its share.
    assert abs(run["theta"][-1] - 0.7) <= event_tol + 1e-12
    blind = simulate(crossing, t_final=1.0, dt=0.1, method="adaptive", rtol=1e-6, atol=1e-8, events=False)
    assert abs(blind["theta"][-1] - 0.7) > 1e3 * event_tol


def test_a_surface_pressed_from_both_sides_is_slid_on():
    # x' = 1 below c, -1 above: x reaches c at t = c and stays there (Filippov), with no chattering.
    loop = toy_loop("toy_sliding", {X: sp.Piecewise((1, X < C), (-1, True)), THETA: sp.Integer(0)}, (0.0, 0.0),
                    {C: 0.3})
    run = simulate(loop, t_final=2.0, dt=0.1, method="adaptive", rtol=1e-8, atol=1e-10)
    stats = run.metadata["adaptive"]
    assert stats["sliding_phases"] == 1
    assert math.isclose(stats["time_sliding"], 1.7, abs_tol=1e-8)
    after = run.t >= 0.3
    # delta (1e-8 in units of g = c - x) is where the two sides are evaluated; the state stays within it
    np.testing.assert_allclose(run["x"][after], 0.3, atol=1e-8)
    np.testing.assert_allclose(run["x"][~after], run.t[~after], atol=1e-12)
    assert stats["accepted_steps"] < 100


def test_a_rate_continuous_across_the_sliding_surface_is_its_value_on_the_surface():
    # x slides on x = c from t = c; theta' = |x - c| is continuous across the surface and 0 on it, as an
    # estimate's rate |s_eps| is on theorem 2's layer edge s = epsilon. The sides are read at g = +-delta:
    # their convex combination alone gives theta' = delta there (theta rose by 1.6e-8 over t = 0.4..2,
    # whatever the tolerance, before the sides were extrapolated to the surface); extrapolated, theta' is
    # zero to second order in delta (1e-16) plus rounding, so theta stays at its value at the crossing,
    # int_0^c (c - x) = c^2/2, to the run's error there.
    loop = toy_loop("toy_sliding_rate", {X: sp.Piecewise((1, X < C), (-1, True)), THETA: sp.Abs(X - C)},
                    (0.0, 0.0), {C: 0.3})
    run = simulate(loop, t_final=2.0, dt=0.1, method="adaptive", rtol=1e-8, atol=1e-10)
    assert run.metadata["adaptive"]["sliding_phases"] == 1
    sliding = run.t >= 0.4
    drift = float(np.ptp(run["theta"][sliding]))
    assert drift <= 1e-14, f"theta drifts by {drift:.3g} while sliding"
    assert abs(run["theta"][-1] - 0.045) <= 1e-10


@pytest.mark.parametrize("name", ["sato2005", "jasim_t1"])
def test_adaptive_agrees_with_rk4_at_a_fine_step(name):
    """Within the sum of the local tolerances of its steps plus RK4's own error (Richardson estimate).

    Each accepted step keeps ``sqrt(mean((e_i / (atol + rtol |x_i|))^2)) <= 1``, so every component's
    local error is at most ``sqrt(n) (atol + rtol |x_i|)``; over a short horizon of a stable loop the
    global error is at most the sum over the steps. RK4's error at ``dt`` is estimated from ``dt/2``.
    """
    loop = load_case(name).loop
    rtol, atol, t_final = 1e-8, 1e-10, 0.5
    run = simulate(loop, t_final=t_final, dt=1e-2, method="adaptive", rtol=rtol, atol=atol)
    rk4 = simulate(loop, t_final=t_final, dt=1e-5, decimation=1000)
    rk4_half = simulate(loop, t_final=t_final, dt=5e-6, decimation=2000)
    steps = run.metadata["adaptive"]["accepted_steps"]
    n = len(loop.states)
    x, x_rk4 = run.states(), rk4.states()
    rk4_error = np.abs(x_rk4 - rk4_half.states())
    bound = math.sqrt(n) * steps * (atol + rtol * np.abs(x_rk4)) + 2 * rk4_error
    assert np.all(np.abs(x - x_rk4) <= bound), np.max(np.abs(x - x_rk4) - bound)


def test_projection_is_exact_on_the_adaptive_path():
    loop = load_case("jasim_t1").loop
    run = simulate(loop, t_final=1.0, dt=1e-3, method="adaptive", rtol=1e-6, atol=1e-8,
                   parameters={"Phi_max": 1.15})
    assert run["Phihat"].max() <= 1.15
    assert math.isclose(run["Phihat"].max(), 1.15)  # it reaches the edge and stays there
    assert run["Phihat"][-1] == 1.15
    for state, (lower, upper) in run.metadata["projection"].items():
        assert np.all((run[state] >= lower) & (run[state] <= upper)), state
    located = [label for _, label in run.metadata["adaptive"]["crossings"]]
    assert "Piecewise condition Phi_max - Phihat = 0" in located


def test_sample_times_are_the_users():
    loop = load_case("sato2005").loop
    times = [0.013, 0.2, 0.5, 0.77]
    run = simulate(loop, t_final=1.0, dt=0.25, method="adaptive", sample_times=times)
    np.testing.assert_array_equal(run.t, [0.0, *times])
    every = simulate(loop, t_final=1.0, dt=0.001, method="adaptive")
    np.testing.assert_allclose(run["x_1"][1:], np.interp(times, every.t, every["x_1"]), atol=1e-6)
    for name in loop.outputs:
        assert run[name].shape == run.t.shape
    with pytest.raises(ModelError, match="sample_times"):
        simulate(loop, t_final=1.0, dt=0.25, method="adaptive", sample_times=[0.5, 0.2])
    with pytest.raises(ModelError, match="sample_times is for method='adaptive'"):
        simulate(loop, t_final=1.0, dt=0.25, sample_times=[0.5])
    with pytest.raises(ModelError, match="rtol"):
        simulate(loop, t_final=1.0, dt=0.25, method="adaptive", rtol=0.0)


def test_a_blow_up_raises_naming_the_signal_and_the_time():
    # theta' = theta^2, theta(0) = 1: theta = 1/(1 - t) passes 1e6 at t = 1 - 1e-6.
    loop = toy_loop("toy_blow_up", {X: sp.Integer(0), THETA: THETA**2}, (0.0, 1.0), {C: 1.0})
    with pytest.raises(SimulationError, match=r"signal 'theta' .* at t = 0\.99") as raised:
        simulate(loop, t_final=2.0, dt=0.01, method="adaptive")
    assert "adaptive" in str(raised.value)


def test_the_fallback_without_compiled_code_keeps_the_estimates_in_their_sets():
    loop = load_case("jasim_t1").loop
    run = simulate(loop, t_final=0.5, dt=1e-2, method="adaptive", compiled=False, parameters={"Phi_max": 1.15})
    assert run.metadata["adaptive"]["fallback"] == "scipy RK45"
    assert run["Phihat"].max() <= 1.15


@pytest.mark.parametrize("case", load_cases(None), ids=lambda case: case.name)
def test_property_verdicts_are_the_same_as_rk4s(case):
    loop = case.loop
    t_final = 2.0
    rk4 = simulate(loop, t_final=t_final, dt=1e-4, decimation=10)
    adaptive = simulate(loop, t_final=t_final, dt=1e-3, method="adaptive", rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(adaptive.t, rk4.t, rtol=0, atol=1e-12)
    on_rk4, on_adaptive = check_case(case, rk4), check_case(case, adaptive)
    assert on_rk4.keys() == on_adaptive.keys()
    assert {k: r.holds for k, r in on_adaptive.items()} == {k: r.holds for k, r in on_rk4.items()}


def test_without_a_compiler_it_falls_back_with_a_warning(monkeypatch):
    monkeypatch.setattr(adaptive, "find_c_compiler", lambda: None)
    monkeypatch.setattr(build, "find_c_compiler", lambda: None)
    loop = toy_loop("toy_no_compiler", {X: sp.Integer(1), THETA: sp.Piecewise((0, X < C), (1, True))}, (0.0, 0.0),
                    {C: 0.3})
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        run = simulate(loop, t_final=1.0, dt=0.1, method="adaptive")
    assert run.metadata["adaptive"]["fallback"] == "scipy RK45"
    assert abs(run["theta"][-1] - 0.7) < 1e-2


# Two theorem 2 draws of the property tests' strategy (case_samples(jasim_t2, 200, seed=0), draws 103 and
# 127) on which the adaptive check once stalled; the values are written out so that a change of the
# strategy does not take the draws away.
_DEAD_ZONE_SETS = {"Psimax_1": 15.529411764705882, "Psimax_2": 2.1981176470588233, "Psimax_3": 0.19764705882352943}
HOPPING = ({**_DEAD_ZONE_SETS, "b_r": 0.5811804634288359, "b_l": -0.327496389712467, "m_r": 0.85, "m_l": 0.85},
           {"q": -1.1624478157296335e-117, "qdot": 0.39718214142573127, "z_1": -5.97251773695289e-247,
            "Zhat_1": 1.5283291900287897e-60, "Zhat_2": -0.013092980872252413, "z_2": -5.97251773695289e-247,
            "Phihat": 1.0315077422529706, "Psihat_1": 15.529411764705882, "Psihat_2": 1.2863407666378601,
            "Psihat_3": 0.09303248860561805, "betahat": 3.0556297415485696e-179})
STICKING = ({**_DEAD_ZONE_SETS, "b_r": 0.5658351702572002, "b_l": -0.7, "m_r": 0.85, "m_l": 0.85},
            {"q": 0.3060455843912763, "qdot": -0.07713903446868053, "z_1": 0.016244826755907004,
             "Zhat_1": -1.1754943508222875e-38, "Zhat_2": -1.1754943508222875e-38, "z_2": 0.016244826755907004,
             "Phihat": 0.1, "Psihat_1": 2.00001, "Psihat_2": 0.3060455843912763,
             "Psihat_3": 0.11385316782542926, "betahat": 1.819443088152521})


def test_a_hop_that_does_not_cross_its_surface_counts_for_the_chattering_guard():
    """On this draw a step's stages left the LuGre observer's |.| surface while the field at the state kept
    it on its side: each hop of event_tol left the mode unchanged, and the run hopped 2e-10 s at a time
    (300,000 steps to t = 0.038 s). Counted as crossings, the hops start the guard after chatter_count of
    them, and the run ends in a few hundred steps (the fine run of the property check, the claims watched)."""
    case = load_case("jasim_t2")
    parameters, initial = HOPPING
    run = simulate(case.loop, t_final=3.0, dt=3e-3, parameters=parameters, initial_state=initial,
                   method="adaptive", rtol=1e-9, atol=1e-11, watch=watch_for(case, case.properties))
    stats = run.metadata["adaptive"]
    assert stats["hops_not_crossing"] > 0 and stats["guards_started"] >= 1
    assert stats["accepted_steps"] < 5_000  # 300,000 (unfinished) before


def test_a_run_that_sticks_at_qdot_0_slides_in_a_few_hundred_steps():
    """Here the link sticks at qdot = 0, where two of the loop's surfaces switch together (the observer's
    |340 Zhat_2 |qdot|/(...) - qdot| and |qdot|). With the one-sided fields taken at g = +-delta, the
    sliding field was off by O(delta) and the steps fell to 1.6e-6 s (100,000 steps to t = 2.66 s, the CI
    draw's 5.4 million); with their limits on the surface (extrapolated from +-delta and +-2 delta) it
    slides on the sat surface and ends in a few hundred steps."""
    case = load_case("jasim_t2")
    parameters, initial = STICKING
    run = simulate(case.loop, t_final=3.0, dt=3e-3, parameters=parameters, initial_state=initial, method="adaptive",
                   rtol=1e-8, atol=1e-10, watch=watch_for(case, case.properties))
    assert run.metadata["adaptive"]["accepted_steps"] < 5_000
    found = check_draw(case, parameters=parameters, initial_state=initial, t_final=3.0)
    assert found.method == "adaptive" and found.outcome == HOLDS, [str(r) for r in found.results.values()]


def test_a_check_run_past_its_step_budget_is_decided_by_the_rk4_pair(monkeypatch):
    """Past the step budget (2 attempts per RK4 step of the law, where the RK4 pair is the cheaper way to
    decide) the adaptive run stops as stalled and the RK4 pair decides the draw: here with a budget of 20
    attempts, which no run of theorem 2 makes it through."""
    case = load_case("jasim_t2")
    assert step_budget(case, 3.0) == 60_000  # 2 x 3 s / 1e-4
    parameters, initial = STICKING
    with pytest.raises(IntegratorStalled, match="too many steps"):
        simulate(case.loop, t_final=3.0, dt=3e-3, parameters=parameters, initial_state=initial, method="adaptive",
                 rtol=1e-8, atol=1e-10, adaptive_options={"max_steps": 20})
    monkeypatch.setattr(properties, "step_budget", lambda case, t_final: 20)
    found = check_draw(case, parameters=parameters, initial_state=initial, t_final=1.0)
    assert found.method == "rk4" and found.outcome == HOLDS, [str(r) for r in found.results.values()]
