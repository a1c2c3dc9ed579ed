"""The runtime monitor of a law, generated from its proof: what the proof needs and a target can observe.

A controller on its target reads, at each sample ``t_k``, the measured plant states ``y``, its own
states ``xi`` (the observer's and the estimates') and its design values ``q``, and applies the
command ``v``. The proof concludes, from the case's rate inequality (``V' <= -k_d s_eps^2``, or
with a supply ``gamma^2 (d/m)^2``) integrated from 0 to ``t``,

    V(t) + D(t) <= V(0) + S(t),   D = int sum rate_i signal_i^2,   S = int gain^2 supply^2,

and, every term of ``V`` being nonnegative, ``term(t) <= V(0) + S(t)`` for each term (the level
sets of ``bounded``); the projection keeps each projected estimate in its set. ``V`` reads the
plant's true parameters (``thetahat - a/(b m)``) and, for an observer, unmeasured states, which
the target does not know. The monitor decides each condition for *every* plant the declaration
allows (the dead zone in its ``bounds``, each other true parameter in the case's
``parameter_ranges``, an unmeasured state anywhere, and at ``t = 0`` in the case's ``state_box``):
by interval arithmetic (:mod:`dzsym.codegen.intervals`), it keeps

* ``L`` >= ``V(0) + S(t)``: the largest ``V(0)`` over the box, plus ``S`` integrated per period with
  the larger of each period's end values of ``gain^2 supply^2``, over the box;
* ``R`` <= ``V(t) + D(t)``: the smallest ``V(t_k)``, plus ``D`` integrated per period with the
  smaller of each period's end values of ``rate signal^2`` (0 where the signal changes sign in the
  period or cannot be observed);

and fires when ``R > L`` (condition ``dissipation``), when a term's smallest value exceeds ``L``
(``bounded:<term>``), or when an estimate leaves its set (``in_sets:<estimate>``). Where the plant
is in the declared set and the proof's inequality holds along the run, no condition fires: the
enclosures hold the true plant's values, and the end values bound a period's integral wherever the
integrand is monotone over the period (a sample period below the signals' time scale: where the
sampled loop follows the proof at all). What it cannot absorb is the sampled loop itself departing
from the proof (the hold's error at a period too long: :func:`dzsym.testing.sampled.largest_period`
finds where), which it reports: that is the proof's conclusion failing on the target.

The tolerance of each comparison is the rounding of the monitor's own sums, :data:`ROUNDING_ULPS`
units in the last place (of the arithmetic its C runs in) of the compared magnitudes per sample
summed (as for the property checks), and for ``in_sets`` the rounding of a float32 target's clip
(:data:`CLIP_ULPS` float32 ulps of the set's edge).

Two CasADi Functions, generated to C with the law's other Functions:

* ``<law>_monitor_start(t, y, xi, q, v) -> mem``: the monitor's memory at the first sample;
* ``<law>_monitor(mem, t, y, xi, q, v) -> (mem_next, margin, failed)``: at each later sample, every
  condition's margin (negative: failed) and ``failed``, the index (from 1, in :attr:`Monitor.conditions`)
  of the first failed condition, 0 when none has.

Everything is read off the case's one declaration: its loop's ``V`` output and its terms, the
dissipation inequality's rates, signals and supply (loop outputs or property values), the
projection sets, the dead zone's parameters and bounds; never a law's name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi
import numpy as np
import sympy as sp

from dzsym.codegen.config import function_name
from dzsym.codegen.interface import controller_interface, held_command_swap
from dzsym.codegen.intervals import IntervalTranslator
from dzsym.derive.case import property_terms
from dzsym.errors import ModelError

__all__ = ["ROUNDING_ULPS", "Monitor", "monitor_functions"]

#: Units in the last place, per sample, of the monitor's sums' rounding (the property checks' figure).
ROUNDING_ULPS = 64
#: float32 units in the last place a target's clip of an estimate may differ from the set's edge by.
CLIP_ULPS = 4
_FLOAT32_EPS = float(np.finfo(np.float32).eps)
_DOUBLE_EPS = float(np.finfo(float).eps)

_CACHE: dict = {}


@dataclass(frozen=True)
class Monitor:
    """A law's runtime monitor: its two Functions, the names of their inputs and its conditions.

    Parameters
    ----------
    start, step : casadi.Function
        ``start(t, y, xi, q, v) -> mem``; ``step(mem, t, y, xi, q, v) -> (mem_next, margin, failed)``.
    measured, controller, parameters : tuple of str
        The names of ``y``, ``xi`` and ``q`` (the controller's interface, as in the FMU).
    conditions : tuple of str
        ``in_sets:<estimate>``, ``dissipation``, ``bounded:<term>``: the rows of ``margin``.
    unknowns : dict
        ``{unknown parameter: (low, high)}``: the box the monitor decides over.
    unobserved : tuple of str
        The states the monitor cannot read (a term or a signal holding one is bounded below by 0).
    claim : str
        The rate inequality the monitor checks.
    """

    start: casadi.Function
    step: casadi.Function
    measured: tuple
    controller: tuple
    parameters: tuple
    conditions: tuple
    unknowns: dict
    unobserved: tuple
    claim: str

    def describe(self) -> str:
        box = ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in self.unknowns.items())
        return (f"runtime monitor of {self.claim}: {len(self.conditions)} conditions "
                f"({', '.join(self.conditions)}) for every plant with {box}"
                + (f"; not read: {', '.join(self.unobserved)}" if self.unobserved else ""))


def _unknown_box(case, loop, known) -> dict:
    """``{parameter symbol: (low, high)}`` for the loop's parameters the controller does not know."""
    box = {}
    for channel, bounds in (case.channel_bounds() if case.bounds is not None else ()):  # each input's dead zone
        if len(channel.parameters) == 4:
            b_r, b_l, m_r, m_l = channel.parameters
            box.update({b_r: bounds.b_r, b_l: bounds.b_l, m_r: bounds.m, m_l: bounds.m})
    by_name = {str(p): p for p in loop.parameters}
    box.update({by_name[k]: v for k, v in case.parameter_ranges.items()})
    return {p: (float(lo), float(hi)) for p, (lo, hi) in box.items() if p not in known}


def _terms(V) -> list:
    """The terms of ``V``, its sum distributed one level (``c (A^2 + B^2)`` gives ``c A^2`` and ``c B^2``)."""
    expanded = sp.expand(V, deep=False, mul=True, multinomial=False, power_exp=False, power_base=False, log=False)
    return list(sp.Add.make_args(expanded))


def _label(term, loop, controller_states, measured_states) -> str:
    read = term.free_symbols
    for group in (controller_states, measured_states, loop.states):
        names = [str(s) for s in group if s in read]
        if names:
            return ",".join(names)
    return str(term)


def monitor_functions(case, *, precision: str = "double") -> Monitor:
    """The :class:`Monitor` of ``case`` (cached per case's loop), built as the module describes.

    ``precision`` is the arithmetic its C will run in (``"single"``: ``casadi_real`` = ``float``): the
    rounding tolerance of its sums is that arithmetic's.

    Raises
    ------
    ModelError
        When the monitor cannot be built soundly: a loop without ``V`` or a rate inequality, an
        inequality with a decay rate or offset (the comparison lemma is not monitored), or an
        unknown the monitor reads without a declared range (one line naming it and the field to add).
    """
    loop = case.require_loop("monitored")
    if precision not in ("double", "single"):
        raise ModelError(f"precision={precision!r} must be 'double' or 'single'")
    unit = _FLOAT32_EPS if precision == "single" else _DOUBLE_EPS
    key = (id(loop), id(case.bounds), tuple(sorted(case.parameter_ranges.items())), tuple(case.state_box.items()),
           precision)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is loop:
        return hit[1]
    if "V" not in loop.outputs or not case.dissipations:
        raise ModelError(f"case {case.name!r} has no V output or rate inequality: there is no proof to monitor")
    if loop.multi_input:
        raise ModelError(f"case {case.name!r} has {len(loop.channels)} input channels; the runtime monitor holds one "
                         "command between samples (single-input laws)")
    law = case.dissipations[0]
    if law.decay is not None or law.offset is not None:
        raise ModelError(f"case {case.name!r}: the runtime monitor checks V(t) + D(t) <= V(0) + S(t); its rate "
                         f"inequality {law.id} has a decay rate or an offset (the comparison lemma is not monitored)")
    interface = controller_interface(loop)
    names = interface.names(loop)
    measured_states = [loop.states[i] for i in interface.measured]
    controller_states = [loop.states[i] for i in interface.controller]
    known_parameters = [loop.parameters[i] for i in interface.parameters]
    unobserved = [loop.states[i] for i in interface.plant if i not in interface.measured]
    held = sp.Symbol(f"{loop.command}_monitored", real=True)
    swap = held_command_swap(loop, held)
    term_of, outputs = property_terms(case, loop, swap)
    box = _unknown_box(case, loop, set(known_parameters))

    t, v = casadi.SX.sym("t"), casadi.SX.sym("v")
    y = casadi.SX.sym("y", len(measured_states))
    xi = casadi.SX.sym("xi", len(controller_states))
    q = casadi.SX.sym("q", len(known_parameters))
    # the first sample's values, kept in the monitor's memory: V(0) is read against V(t) at the same plant
    t0, y0 = casadi.SX.sym("t0"), casadi.SX.sym("y0", len(measured_states))
    xi0 = casadi.SX.sym("xi0", len(controller_states))
    first = {s: sp.Symbol(f"{s}__first", real=True) for s in (loop.time, *measured_states, *controller_states,
                                                               *unobserved)}
    points = {loop.time: t, held: v, **{s: y[j] for j, s in enumerate(measured_states)},
              **{s: xi[j] for j, s in enumerate(controller_states)},
              **{s: q[j] for j, s in enumerate(known_parameters)},
              first[loop.time]: t0, **{first[s]: y0[j] for j, s in enumerate(measured_states)},
              **{first[s]: xi0[j] for j, s in enumerate(controller_states)}}
    intervals = {p: (casadi.SX(lo), casadi.SX(hi)) for p, (lo, hi) in box.items()}
    for state in unobserved:  # anywhere while running; at t = 0 in the declared initial set
        intervals[state] = (casadi.SX(-math.inf), casadi.SX(math.inf))
        name = case.tied_states.get(str(state), str(state))
        low, high = case.state_box.get(name, (-math.inf, math.inf))
        intervals[first[state]] = (casadi.SX(float(low)), casadi.SX(float(high)))
    allowed = set(points) | set(intervals)

    def readable(expr, what):
        stray = sorted(str(s) for s in sp.sympify(expr).free_symbols - allowed)
        if stray:
            raise ModelError(f"case {case.name!r}: the monitor's {what} reads {stray}, unknown to the controller and "
                             "without a declared range; declare parameter_ranges={"
                             + ", ".join(f"{name!r}: (low, high)" for name in stray) + "}")

    V = outputs["V"]
    readable(V, "V")
    enclose = IntervalTranslator(points, intervals)
    unknown = set(box)
    terms = _terms(V)
    hidden = [term for term in terms if term.free_symbols & set(unobserved)]
    seen = [term for term in terms if term not in hidden]
    hidden_now = sum((enclose(term)[0] for term in hidden), casadi.SX(0.0))  # each >= its enclosure's low end
    hidden_first = sum((enclose(term.xreplace(first))[1] for term in hidden), casadi.SX(0.0))
    seen_first = sum((term.xreplace(first) for term in seen), sp.S.Zero)

    def difference_low(expr):
        """The low end of ``expr`` over the box, its terms grouped by their unknown factor (after expanding, the
        squares of the unknowns cancel between V(t) and V(0): ``(e - p)^2 - (e0 - p)^2 = e^2 - e0^2 - 2 p (e - e0)``)."""
        expanded = sp.expand(expr, power_exp=False, power_base=False, log=False)
        groups: dict = {}
        for piece in sp.Add.make_args(expanded):
            known, factor = piece.as_independent(*unknown, as_Add=False)
            groups[factor] = groups.get(factor, sp.S.Zero) + known
        total = casadi.SX(0.0)
        for factor, known in groups.items():
            if factor == 1:
                total += enclose(known)[0]
            else:
                total += IntervalTranslator._product(enclose(factor), enclose(known))[0]
        return total

    # V(t) - V(0) from below, for every plant of the box; and each term's excess over V(0), for the level sets
    decrease = difference_low(sum(seen, sp.S.Zero) - seen_first) + hidden_now - hidden_first
    level_terms = [(term, difference_low(term - seen_first) - hidden_first) for term in seen]
    scale = sum((casadi.fabs(enclose(term.xreplace(first))[1]) for term in terms), casadi.SX(0.0))

    # each rate term: (rate_lo, signal_lo, signal_hi) at a sample; each supply: (gain^2 hi, |signal| hi)
    rates = []
    for rate_name, signal_name in law.rates:
        rate, signal = sp.sympify(term_of(rate_name)), sp.sympify(term_of(signal_name))
        readable(rate, f"rate {rate_name}")
        readable(signal, f"signal {signal_name}")
        rates.append((enclose(rate)[0], *enclose(signal)))
    supplies = []
    if law.supply:
        gain, signal = (sp.sympify(term_of(n)) for n in law.supply)
        readable(gain, f"gain {law.supply[0]}")
        readable(signal, f"supply {law.supply[1]}")
        g_lo, g_hi = enclose(gain)
        s_lo, s_hi = enclose(signal)
        supplies.append((casadi.fmax(g_lo * g_lo, g_hi * g_hi), casadi.fmax(-s_lo, s_hi)))
    ends = casadi.vertcat(*[casadi.vertcat(*r) for r in rates], *[casadi.vertcat(*s) for s in supplies])
    ends = ends if ends.numel() else casadi.SX(0, 1)
    ends_of = casadi.Function("ends", [t, y, xi, q, v], [ends])

    projected = []
    for state, (lower, upper_edge) in loop.projection.items():
        j = controller_states.index(state)
        lo, hi = (enclose.points.translate(sp.sympify(e)) for e in (lower, upper_edge))
        projected.append((str(state), xi[j], lo, hi))

    # memory: [D, S, samples, t_prev, v_prev, t0, y0, xi0, the previous sample's ends (under its own command)]
    n_ends, n_y, n_xi = ends.numel(), len(measured_states), len(controller_states)
    identifier = function_name(loop.name, "monitor")
    mem0 = casadi.vertcat(0.0, 0.0, 0.0, t, v, t, y, xi, ends)
    start = casadi.Function(f"{identifier}_start", [t, y, xi, q, v], [casadi.cse(mem0)], ["t", "y", "xi", "q", "v"],
                            ["mem"])
    mem = casadi.SX.sym("mem", 6 + n_y + n_xi + n_ends)
    D, S, count, t_prev, v_prev = (mem[i] for i in range(5))
    initial = casadi.vertcat(mem[5], mem[6:6 + n_y], mem[6 + n_y:6 + n_y + n_xi])
    previous = mem[6 + n_y + n_xi:] if n_ends else casadi.SX(0, 1)
    period = t - t_prev
    at_end = ends_of(t, y, xi, q, v_prev)  # the period's end, under the command held over it
    dissipated, offset = casadi.SX(0.0), 0
    for _ in rates:
        a_rate, a_lo, a_hi = (previous[offset + i] for i in range(3))
        b_rate, b_lo, b_hi = (at_end[offset + i] for i in range(3))
        positive = casadi.logic_and(a_lo > 0, b_lo > 0)
        negative = casadi.logic_and(a_hi < 0, b_hi < 0)
        size = casadi.if_else(positive, casadi.fmin(a_lo, b_lo),
                              casadi.if_else(negative, casadi.fmin(-a_hi, -b_hi), 0.0))
        rate = casadi.fmin(a_rate, b_rate)
        # a negative rate's term has no lower bound from the ends: -inf, the check off (sound)
        dissipated += casadi.if_else(rate >= 0, period * rate * size * size, -math.inf)
        offset += 3
    supplied = casadi.SX(0.0)
    for _ in supplies:
        a_gain, a_size = previous[offset], previous[offset + 1]
        b_gain, b_size = at_end[offset], at_end[offset + 1]
        size = casadi.fmax(a_size, b_size)
        supplied += period * casadi.fmax(a_gain, b_gain) * size * size
        offset += 2
    S_next, D_next, count_next = S + supplied, D + dissipated, count + 1
    tolerance = ROUNDING_ULPS * unit * (count_next + 16) * casadi.fmax(1.0, casadi.fmax(
        scale, casadi.fabs(D_next) + casadi.fabs(S_next)))
    margins, conditions = [], []
    for name, estimate, lo, hi in projected:
        slack = CLIP_ULPS * _FLOAT32_EPS * casadi.fmax(1.0, casadi.fmax(casadi.fabs(lo), casadi.fabs(hi)))
        margins.append(casadi.fmin(estimate - lo, hi - estimate) + slack)
        conditions.append(f"in_sets:{name}")
    margins.append(S_next + tolerance - (decrease + D_next))
    conditions.append("dissipation")
    for term, excess in level_terms:
        margins.append(S_next + tolerance - excess)
        conditions.append(f"bounded:{_label(term, loop, controller_states, measured_states)}")
    failed = casadi.SX(0.0)
    for index in reversed(range(len(margins))):
        failed = casadi.if_else(casadi.logic_not(margins[index] >= 0), index + 1, failed)  # NaN: failed too
    mem_next = casadi.vertcat(D_next, S_next, count_next, t, v, mem[5:6 + n_y + n_xi], ends)
    outputs_now = casadi.Function("monitor_at", [t, y, xi, q, v, t0, y0, xi0, mem],
                                  [mem_next, casadi.vertcat(*margins), failed])
    mem_next, margin, failed = outputs_now(t, y, xi, q, v, initial[0], initial[1:1 + n_y], initial[1 + n_y:], mem)
    step = casadi.Function(identifier, [mem, t, y, xi, q, v],
                           [casadi.cse(mem_next), casadi.cse(margin), failed],
                           ["mem", "t", "y", "xi", "q", "v"], ["mem_next", "margin", "failed"])
    built = Monitor(start, step, tuple(names["measured"]), tuple(names["controller"]), tuple(names["parameters"]),
                    tuple(conditions), {str(p): b for p, b in box.items()}, tuple(map(str, unobserved)), law.claim)
    _CACHE[key] = (loop, built)
    return built
