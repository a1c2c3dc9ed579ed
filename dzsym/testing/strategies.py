"""Hypothesis strategies for dead-zone parameters, bounds and commands.

Built by construction (``@st.composite``), not by ``assume``, so every draw is valid.
"""

from __future__ import annotations

from dataclasses import dataclass

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import seed as fix_seed
from hypothesis import strategies as st

from dzsym.model.deadzone import DeadZone, DeadZoneBounds

__all__ = ["finite_floats", "dead_zone_bounds", "dead_zones", "commands", "LoopDraw", "loop_draws", "case_draws", "case_samples",
           "ESTIMATE_BOX"]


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


#: Where unprojected estimates start unless a case says otherwise (paper 001's two cases span it).
ESTIMATE_BOX = (0.35, 0.85)


@dataclass(frozen=True)
class LoopDraw:
    """One random closed-loop configuration: parameter overrides and initial-state overrides."""

    parameters: dict
    initial_state: dict

    def describe(self) -> str:
        """A one-line summary for ``hypothesis.note``."""
        values = {**self.parameters, **self.initial_state}
        return ", ".join(f"{k}={v:.6g}" for k, v in values.items())


def _set_values(loop, parameters):
    """``{estimate name: (lo, hi)}`` of the loop's projection sets, as numbers."""
    values = {**loop.defaults}
    by_name = {str(p): p for p in loop.parameters}
    for key, value in parameters.items():
        values[by_name[key]] = value
    return {str(e): (float(lo.xreplace(values)), float(hi.xreplace(values)))
            for e, (lo, hi) in loop.projection.items()}


@st.composite
def loop_draws(draw, loop, *, bounds: DeadZoneBounds, state_box: dict, tied_states: dict | None = None,
               estimate_box=ESTIMATE_BOX, base: dict | None = None, vary_state=True, vary_estimates=True,
               extra: dict | None = None):
    """A :class:`LoopDraw` for ``loop``: a dead zone inside ``bounds``, initial states in ``state_box``.

    Parameters
    ----------
    loop : ClosedLoop
    bounds : DeadZoneBounds
        The known bounds; ``b_r``, ``b_l`` and the common slope ``m_r = m_l`` are drawn in them.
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
    zone = draw(dead_zones(bounds=bounds))
    parameters = dict(base or {})
    parameters.update({"b_r": zone.b_r, "b_l": zone.b_l, "m_r": zone.m_r, "m_l": zone.m_l})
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
        sets = _set_values(loop, parameters)
        for name in loop.laws["adaptation"]:  # the estimates, in state order
            lo, hi = sets.get(name, estimate_box)
            initial[name] = draw(finite_floats(lo, hi))
    return LoopDraw(parameters=parameters, initial_state=initial)


def case_draws(case, *, preset: str | None = None, **options):
    """:func:`loop_draws` of a case's loop, with its bounds, state box, tied states, estimate box and preset.

    The preset's parameters are the base of every draw and its initial states are kept unless drawn.
    """
    loop = case.require_loop("drawn")
    chosen = case.preset_values(preset)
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
