"""Hypothesis strategies for dead-zone parameters, bounds, commands and closed-loop draws, with the
fixed draws beside them (:mod:`dzsym.testing.draws`, re-exported here): the edge draws
(:func:`edge_draws`) and the sampled states a pointwise claim is read at (:func:`state_points`).

Built by construction (``@st.composite``), not by ``assume``, so every draw is valid.
"""

from __future__ import annotations

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import seed as fix_seed
from hypothesis import strategies as st

from dzsym.model.deadzone import DeadZone, DeadZoneBounds
from dzsym.testing.draws import (
    EDGE_FRACTIONS,
    EDGE_SPREAD,
    ESTIMATE_BOX,
    LoopDraw,
    channel_parameters,
    edge_draws,
    set_values,
    state_points,
    state_ranges,
    tight_hypothesis_values,
)

__all__ = ["finite_floats", "dead_zone_bounds", "dead_zones", "commands", "LoopDraw", "loop_draws", "case_draws", "case_samples",
           "edge_draws", "tight_hypothesis_values", "state_ranges", "state_points", "ESTIMATE_BOX", "EDGE_SPREAD",
           "EDGE_FRACTIONS"]


def finite_floats(min_value, max_value):
    """Finite floats in ``[min_value, max_value]`` (no NaN, no infinity)."""
    return st.floats(min_value=min_value, max_value=max_value, allow_nan=False, allow_infinity=False)


@st.composite
def dead_zone_bounds(draw, *, largest=5.0):
    """Random admissible :class:`DeadZoneBounds` (``0 < min <= max`` for ``b_r`` and ``m``, ``b_l < 0``)."""
    b_r = sorted(draw(st.lists(finite_floats(1e-3, largest), min_size=2, max_size=2)))
    b_l = sorted(draw(st.lists(finite_floats(-largest, -1e-3), min_size=2, max_size=2)))
    m = sorted(draw(st.lists(finite_floats(1e-2, largest), min_size=2, max_size=2)))
    return DeadZoneBounds(b_r=tuple(b_r), b_l=tuple(b_l), m=tuple(m))


@st.composite
def dead_zones(draw, *, bounds: DeadZoneBounds | None = None, equal_slopes=True):
    """A :class:`DeadZone` inside ``bounds`` (drawn too when omitted)."""
    bounds = draw(dead_zone_bounds()) if bounds is None else bounds
    b_r = draw(finite_floats(*map(float, bounds.b_r)))
    b_l = draw(finite_floats(*map(float, bounds.b_l)))
    m_r = draw(finite_floats(*map(float, bounds.m)))
    m_l = m_r if equal_slopes else draw(finite_floats(*map(float, bounds.m)))
    return DeadZone(b_r=b_r, b_l=b_l, m_r=m_r, m_l=m_l)


def commands(*, largest=50.0):
    """Dead-zone commands ``v``."""
    return finite_floats(-largest, largest)


@st.composite
def loop_draws(draw, loop, *, bounds: DeadZoneBounds, state_box: dict, tied_states: dict | None = None,
               estimate_box=ESTIMATE_BOX, base: dict | None = None, vary_state=True, vary_estimates=True,
               extra: dict | None = None):
    """A :class:`LoopDraw` for ``loop``: a dead zone inside ``bounds``, initial states in ``state_box``.

    Parameters
    ----------
    loop : ClosedLoop
    bounds : DeadZoneBounds or tuple of DeadZoneBounds
        The known bounds; ``b_r``, ``b_l`` and the common slope ``m_r = m_l`` are drawn in them (one
        per input channel of a multi-input loop, each channel drawn independently).
    state_box : dict
        ``{state name: (low, high)}`` for the plant (and observer) states to vary.
    tied_states : dict, optional
        ``{state name: other state name}``: drawn equal to the other (copies of one physical state).
    estimate_box : (float, float)
        Where unprojected estimates start; projected ones start anywhere inside their sets.
    base : dict, optional
        Parameter values every draw starts from (a case's preset), by name.
    vary_state, vary_estimates : bool
        Keep the loop's own initial state (or estimates) when false.
    extra : dict, optional
        ``{parameter name: strategy}`` for further parameters to draw.
    """
    parameters = dict(base or {})
    for names, channel_bounds in channel_parameters(loop, bounds):
        zone = draw(dead_zones(bounds=channel_bounds))  # each channel's dead zone on its own
        parameters.update(dict(zip(names, (zone.b_r, zone.b_l, zone.m_r, zone.m_l))))
    for name, strategy in (extra or {}).items():
        parameters[name] = draw(strategy)
    initial = {}
    names = [str(s) for s in loop.states]
    if vary_state:
        for name, (lo, hi) in state_box.items():
            if name in names:
                initial[name] = draw(finite_floats(lo, hi))
        for copy, original in (tied_states or {}).items():
            if original in initial:
                initial[copy] = initial[original]
    if vary_estimates:
        sets = set_values(loop, parameters)
        for name in loop.laws["adaptation"]:  # the estimates, in state order
            lo, hi = sets.get(name, estimate_box)
            initial[name] = draw(finite_floats(lo, hi))
    return LoopDraw(parameters=parameters, initial_state=initial)


def case_draws(case, *, preset: str | None = None, **options):
    """:func:`loop_draws` of a case's loop, with its bounds, state box, tied states, estimate box, design
    ranges (each design value drawn in its range) and preset.

    The preset's parameters are the base of every draw and its initial states are kept unless drawn.
    """
    loop = case.require_loop("drawn")
    chosen = case.preset_values(preset)
    designs = {k: finite_floats(*map(float, r)) for k, r in case.design_ranges.items() if k not in chosen.parameters}
    options["extra"] = {**designs, **(options.get("extra") or {})}
    return loop_draws(loop, bounds=case.bounds, state_box=case.state_box, tied_states=case.tied_states,
                      estimate_box=case.estimate_box, base=chosen.parameters, **options).map(
        lambda d: LoopDraw(d.parameters, {**chosen.initial_state, **d.initial_state}))


def case_samples(case, count: int, *, seed: int = 0) -> list:
    """``count`` draws of :func:`case_draws`, the same on every machine for one ``seed`` (no database).

    What ``dzsym check`` and ``dzsym mutate`` simulate: the property tests' strategy, outside a test.
    """
    drawn = []

    @fix_seed(seed)
    @settings(max_examples=count, database=None, phases=[Phase.generate], deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(draw=case_draws(case))
    def collect(draw):
        drawn.append(draw)

    collect()
    return drawn[:count]
