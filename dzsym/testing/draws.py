"""The fixed draws of a law's closed loop, drawn without hypothesis (numpy alone): one configuration
(:class:`LoopDraw`), the edge draws where the claims have the least slack (:func:`edge_draws`) and the
sampled states a pointwise claim is read at (:func:`state_points`).

Apart from :mod:`dzsym.testing.strategies` (hypothesis's strategies, which re-exports these) because a
run that reads the rate at sampled states (``dzsym simulate``) should not import hypothesis, a third of
a second of its start-up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dzsym.derive.case import STATE_SPREADS
from dzsym.model.deadzone import DeadZoneBounds

__all__ = ["DEAD_ZONE_NAMES", "channel_parameters", "LoopDraw", "edge_draws", "tight_hypothesis_values", "state_ranges", "state_points", "ESTIMATE_BOX",
           "EDGE_SPREAD", "EDGE_FRACTIONS", "set_values"]


#: Where unprojected estimates start unless a case says otherwise (paper 001's two cases span it).
ESTIMATE_BOX = (0.35, 0.85)
#: How many times wider than the estimate box the edge draws start unprojected estimates (see
#: :func:`edge_draws`): law W's box, 0.5 wide, becomes (-1.9, 3.1), errors of up to about 2.7 in the
#: estimates, enough for ``|theta_tilde_i Y_i|`` to exceed the robust term's slack ``k* - |d|/m``.
EDGE_SPREAD = STATE_SPREADS[-1]
#: Where in its box or set :func:`edge_draws` starts each state and estimate: the two ends, and 0.9.
EDGE_FRACTIONS = (0.0, 1.0, 0.9)


@dataclass(frozen=True)
class LoopDraw:
    """One random closed-loop configuration: parameter overrides and initial-state overrides."""

    parameters: dict
    initial_state: dict

    def describe(self) -> str:
        """A one-line summary for ``hypothesis.note``."""
        values = {**self.parameters, **self.initial_state}
        return ", ".join(f"{k}={v:.6g}" for k, v in values.items())


def set_values(loop, parameters):
    """``{estimate name: (lo, hi)}`` of the loop's projection sets, as numbers."""
    values = {**loop.defaults}
    by_name = {str(p): p for p in loop.parameters}
    for key, value in parameters.items():
        values[by_name[key]] = value
    return {str(e): (float(lo.xreplace(values)), float(hi.xreplace(values)))
            for e, (lo, hi) in loop.projection.items()}


#: The dead-zone parameters' names of a loop whose single channel does not list its own.
DEAD_ZONE_NAMES = ("b_r", "b_l", "m_r", "m_l")


def channel_parameters(loop, bounds) -> tuple:
    """``((names, bounds), ...)``: per input channel of ``loop``, its ``(b_r, b_l, m_r, m_l)`` names and its bounds.

    ``bounds`` is one :class:`DeadZoneBounds` (a single-input loop) or one per channel.
    """
    channels = loop.channels
    per_channel = bounds if isinstance(bounds, tuple) else (bounds,)
    if len(per_channel) != len(channels):
        raise ValueError(f"closed loop {loop.name!r} has {len(channels)} input channels and {len(per_channel)} bounds")
    return tuple((c.parameter_names or DEAD_ZONE_NAMES, b) for c, b in zip(channels, per_channel))


def _suffixes(case) -> tuple:
    """The suffix of each channel's known-bound names: ``""`` for one channel (``rho``), ``_j`` for several (``rho_2``)."""
    channels = case.loop.channels
    return ("",) if len(channels) == 1 else tuple(f"_{j + 1}" for j in range(len(channels)))


def tight_hypothesis_values(case, parameters: dict) -> dict:
    """The case's :attr:`~dzsym.derive.case.Case.hypothesis_values` with the known dead-zone bounds among them
    (``m_min``, ``m_max``, ``rho``: :meth:`~dzsym.model.deadzone.DeadZoneBounds.named_values` of its
    ``bounds``) replaced by the bounds of a designer who knew the drawn dead zone exactly.

    Those bounds still hold the truth, so every claim still covers the draw, and they leave the robust
    gain no conservatism: ``k* = rho/m_min`` becomes the dead zone's own ``|d|/m`` (0.7 for theorem 1's
    edge, against 1.03 at the declared bounds, whose ``m_max/m_min`` leaves 0.33 of slack).
    """
    values = dict(case.hypothesis_values)
    for (names, bounds), suffix in zip(channel_parameters(case.loop, case.bounds), _suffixes(case)):
        b_r, b_l, m_r, m_l = names
        declared = bounds.named_values(suffix=suffix)
        slopes = sorted((float(parameters[m_r]), float(parameters[m_l])))
        exact = DeadZoneBounds(b_r=(parameters[b_r],) * 2, b_l=(parameters[b_l],) * 2,
                               m=tuple(slopes)).named_values(suffix=suffix)
        values.update({k: exact[k] for k, v in declared.items() if values.get(k) == v})
    return values


def edge_draws(case, *, preset: str | None = None) -> list:
    """Three draws at the edges of what the claims cover, where they have the least slack.

    All take the dead zone at its largest disturbance (``b_r`` and ``-b_l`` at their upper bounds,
    ``m_r = m_l = m_max``: ``|d|`` reaches ``rho``) and each design value a hypothesis bounds at that
    bound (:meth:`~dzsym.derive.case.Case.design_extremes`), at the known bounds of a designer who knew
    that dead zone exactly (:func:`tight_hypothesis_values`: ``k* = |d|/m``). They start the
    drawn states and the estimates at fractions :data:`EDGE_FRACTIONS` (0, 1 and 0.9) of their boxes
    and sets (observer states at the complementary fraction, so that the observer error starts away
    from zero: a zero one stays zero without its correction and hides a dropped one):

    - at 0 and 1, a projected estimate starts on an edge of its set, and leaves it at once if its
      projection is gone;
    - at 0.9, a projected estimate starts inside, near the upper edge: above the truth, with room to
      move. An update law that only increases an estimate (``eta |alpha| |s_eps|``) is held at zero
      on the edge by the projection, mistyped or not; inside, a mistyped gain shows.

    An unprojected estimate starts in the case's estimate box widened :data:`EDGE_SPREAD` times about
    its centre: the claims hold from any initial estimate, the box is only where the papers' cases
    start, and an estimate far from the truth leaves a cross term ``theta_tilde Y s_eps`` in ``V'``
    (from a mistyped update law) larger than the slack of the robust term that hides it.
    """
    loop = case.require_loop("drawn")
    chosen = case.preset_values(preset)
    zone = dict(chosen.parameters)
    for names, bounds in channel_parameters(loop, case.bounds):  # every channel at its largest disturbance
        b_r, b_l, m = (float(bounds.b_r[1]), float(bounds.b_l[0]), float(bounds.m[1]))
        zone.update(dict(zip(names, (b_r, b_l, m, m))))
    names = [str(x) for x in loop.states]
    observers = set(loop.laws.get("observer") or ())
    wide = _widened(case.estimate_box, EDGE_SPREAD)

    draws = []
    for fraction in EDGE_FRACTIONS:
        parameters = {**zone, **{k: _at(r, fraction) for k, r in case.design_ranges.items() if k not in chosen.parameters}}
        parameters.update(case.design_extremes(parameters, preset=preset,
                                               hypothesis_values=tight_hypothesis_values(case, parameters)))
        sets = set_values(loop, parameters)
        initial = dict(chosen.initial_state)
        initial.update({k: _at(box, 1 - fraction if k in observers else fraction)
                        for k, box in case.state_box.items() if k in names})
        for copy, original in case.tied_states.items():
            if original in initial:
                initial[copy] = initial[original]
        for estimate in loop.laws["adaptation"]:
            initial[estimate] = _at(sets[estimate], fraction) if estimate in sets else _at(wide, fraction)
        draws.append(LoopDraw(dict(parameters), initial))
    return draws


def _at(box, fraction) -> float:
    return float(box[0]) + fraction * (float(box[1]) - float(box[0]))


def _widened(box, spread) -> tuple:
    """``box`` widened ``spread`` times about its centre."""
    low, high = map(float, box)
    centre, half = (low + high) / 2, spread * (high - low) / 2
    return (centre - half, centre + half)


def state_ranges(case, parameters: dict, *, spread: float = 1.0) -> dict:
    """``{state name: (low, high)}``: where :func:`state_points` draws each state of the case's loop.

    A state of the case's state box, and an unprojected estimate (the estimate box), take that box
    widened ``spread`` times about its centre; a projected estimate takes its set at ``parameters``
    (the projection keeps the law's estimate there whatever the spread). A tied state copies its
    original and is not listed; a state with no box is not listed either (it keeps its initial value).
    """
    loop = case.require_loop("drawn")
    names = [str(x) for x in loop.states]
    sets = set_values(loop, parameters)
    ranges = {k: _widened(box, spread) for k, box in case.state_box.items() if k in names and k not in case.tied_states}
    for estimate in loop.laws["adaptation"]:
        ranges[estimate] = sets[estimate] if estimate in sets else _widened(case.estimate_box, spread)
    return ranges


def state_points(case, draw: LoopDraw, count: int, *, spread: float = 1.0, seed: int = 0) -> tuple:
    """``(t, X)``: ``count`` points of the case's loop drawn uniformly in :func:`state_ranges` and in time
    over the check horizon, the same for one ``seed`` on every machine.

    ``t`` has shape ``(count,)`` (sorted), ``X`` shape ``(n_states, count)`` in the loop's state order;
    a state with no range keeps ``draw``'s initial value (or the loop's), a tied state its original's.
    Where a pointwise claim (the rate inequality) is read between the states a run visits.
    """
    loop = case.require_loop("drawn")
    rng = np.random.default_rng(seed)
    names = [str(x) for x in loop.states]
    ranges = state_ranges(case, draw.parameters, spread=spread)
    X = np.empty((len(names), count))
    for i, (name, start) in enumerate(zip(names, loop.initial_state)):
        if name in ranges:
            X[i] = rng.uniform(*ranges[name], count)
        else:
            X[i] = float(draw.initial_state.get(name, start))
    for copy, original in case.tied_states.items():
        if copy in names and original in names:
            X[names.index(copy)] = X[names.index(original)]
    return np.sort(rng.uniform(0.0, float(case.horizons.check), count)), X
