"""A case's claimed properties read as the run goes: integrals integrated by the compiled adaptive
integrator, pointwise inequalities watched at every accepted step, in memory independent of the horizon.

:func:`watch_for` turns a case's rate inequality (:class:`~dzsym.derive.case.Dissipation`) and the
properties of :mod:`dzsym.testing.properties` into a :class:`~dzsym.codegen.adaptive.Watch`: CasADi
expressions that the driver (``adaptive_driver.c``) compiles with the loop's right-hand side.

- **Quadratures**: ``D(t) = int_0^t sum_i rate_i signal_i^2`` (dissipated) and
  ``S(t) = int_0^t gain^2 supply^2`` (supplied) are two more states of the run
  (:data:`QUADRATURES`), inside the step-size control: their error is held to the run's tolerances
  like every state's, so the integrated checks no longer depend on how densely the run is sampled
  (a trapezoid over the samples did).
- **Monitor**: every pointwise side ``f(t) <= g(t)`` of the checks (each term of ``V`` against its
  level, ``V`` against ``V(0)``, ``V + D`` against ``V(0) + S``, ``V'`` against the claimed rate
  with its rounding bound, each projected estimate against its set) is evaluated at the end of
  every accepted step (and every hop across a switching surface); the driver keeps only the
  smallest ``g - f`` per side, its time and both sides there. Constant parts of ``g`` (``V(0)``,
  the rounding floor) are added afterwards (:func:`offset`), since ``min (g + c - f) = c + min (g - f)``.

What is not watched is read at the run's samples, whose number the caller chooses (a plot's
resolution, not the horizon's): the windowed form ``dissipation_windows`` (it needs the running
minimum of ``V + D - S``, which the samples give), ``energy`` (at ``T``) and the measured time to
enter ``Omega_eps``.
"""

from __future__ import annotations

import casadi
import numpy as np
import sympy as sp

from dzsym.codegen.adaptive import Watch
from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.derive.case import property_parts
from dzsym.errors import ModelError
from dzsym.simulate.integrate import functions_for
from dzsym.testing.rate import UNIT_ROUNDOFF, rate_function
from dzsym.testing.terms import lyapunov_terms

__all__ = ["QUADRATURES", "WATCHED", "has_integrals", "integrals", "monitor_extremes", "offset", "property_of",
           "quadrature_names", "watch_for"]

#: The signals the quadratures add to a watched run, per rate inequality ``ID``: ``D(t)`` and ``S(t)``
#: as ``int_dissipated@ID`` and ``int_supplied@ID``.
QUADRATURES = ("int_dissipated", "int_supplied")
#: The properties the monitor reads at every accepted step (``bounded`` of an inequality with a decay
#: rate compares with the comparison lemma's bound, an integral of the run: it is read at the samples).
WATCHED = ("in_sets", "lyapunov", "dissipation", "bounded", "rate")

_CACHE: dict = {}


def property_of(label: str) -> str:
    """The property a monitor label belongs to (``"bounded|s_eps"`` -> ``"bounded"``, ``"rate@G2|V'"`` ->
    ``"rate@G2"``)."""
    return label.split("|", 1)[0]


def offset(label: str, V0: float, floor: float) -> float:
    """The constant part of ``g`` left out of the monitor for ``label``: ``V(0)`` plus the rounding floor
    for the level-set checks (``lyapunov``, ``dissipation``, ``bounded``), nothing for the others."""
    base, _ = property_parts(property_of(label))
    return V0 + floor if base in ("lyapunov", "dissipation", "bounded") else 0.0


def quadrature_names(law_id: str) -> tuple:
    """The signals of inequality ``law_id``'s integrals in a watched run."""
    return tuple(f"{name}@{law_id}" for name in QUADRATURES)


class _Names:
    """SX of every name a property may use (``t``, states, parameters, outputs) at one ``(t, x, p)``."""

    def __init__(self, loop, t, x, p):
        functions = functions_for(loop, compiled=False)
        y = functions.outputs(t, x, p)
        self.loop = loop
        self.by_name = {"t": t, **{str(s): x[i] for i, s in enumerate(loop.states)},
                        **{str(s): p[i] for i, s in enumerate(loop.parameters)},
                        **{name: y[i] for i, name in enumerate(functions.output_names)}}
        self.symbols = {loop.time: t, **{s: x[i] for i, s in enumerate(loop.states)},
                        **{s: p[i] for i, s in enumerate(loop.parameters)}}

    def expression(self, expr):
        """The SX of a sympy expression whose free symbols are names of the loop (matched by name)."""
        expr = sp.sympify(expr)
        mapping = {}
        for symbol in expr.free_symbols:
            if str(symbol) not in self.by_name:
                raise ModelError(f"closed loop {self.loop.name!r} has no signal or parameter {str(symbol)!r}")
            mapping[symbol] = self.by_name[str(symbol)]
        return CasadiTranslator(mapping).translate(expr) if mapping else casadi.SX(float(expr))


def _value(case, names: _Names, name: str):
    """A rate or gain of the case's inequality as SX: a parameter, a number or an expression of property
    values, parameters and signals (as :func:`dzsym.testing.properties._value` reads it along samples)."""
    if name in (str(s) for s in names.loop.parameters):
        return names.by_name[name]
    if name not in case.property_values:
        raise ModelError(f"case {case.name!r}: {name!r} is neither a parameter of the loop nor in property_values")
    value = sp.sympify(case.property_values[name])
    numbers = {k: sp.sympify(v) for k, v in case.property_values.items() if not sp.sympify(v).free_symbols}
    value = value.xreplace({s: numbers[str(s)] for s in value.free_symbols
                            if str(s) in numbers and str(s) not in names.by_name})
    return names.expression(value)


def _sympy_value(case, loop, name: str):
    """The sympy expression behind a rate, gain or signal, in the loop's own symbols (for its switching
    surfaces), or 0 for a parameter or a number."""
    if name in loop.outputs:
        return sp.sympify(loop.outputs[name])
    if name not in case.property_values or name in (str(s) for s in loop.parameters):
        return sp.S.Zero
    value = sp.sympify(case.property_values[name])
    numbers = {k: sp.sympify(v) for k, v in case.property_values.items() if not sp.sympify(v).free_symbols}
    own = {str(s): s for s in (loop.time, *loop.states, *loop.parameters)}
    mapping = {}
    for symbol in value.free_symbols:
        key = str(symbol)
        mapping[symbol] = own.get(key, sp.sympify(loop.outputs[key]) if key in loop.outputs else numbers.get(key, symbol))
    return value.xreplace(mapping)


def _rates(case, names: _Names, law):
    """``(dissipated, supplied, magnitude)`` of the rate inequality ``law`` as SX (as
    :func:`dzsym.testing.properties._rate_terms` reads them at samples)."""
    dissipated, size = casadi.SX(0.0), casadi.SX(0.0)
    for rate, signal in law.rates:
        term = _value(case, names, rate) * names.by_name[signal] ** 2
        dissipated, size = dissipated + term, size + casadi.fabs(term)
    if law.decay is not None:
        term = _value(case, names, law.decay) * names.by_name["V"]
        dissipated, size = dissipated + term, size + casadi.fabs(term)
    supplied = casadi.SX(0.0)
    if law.supply:
        gain, signal = law.supply
        supplied = _value(case, names, gain) ** 2 * names.by_name[signal] ** 2
    if law.offset is not None:
        supplied = supplied + _value(case, names, law.offset)
    return dissipated, supplied, size + casadi.fabs(supplied)


def _watched(case, name) -> bool:
    base, _ = property_parts(name)
    if base not in WATCHED:
        return False
    return base != "bounded" or case.dissipation_of(name).decay is None


def watch_for(case, properties, *, loop=None) -> Watch:
    """The :class:`~dzsym.codegen.adaptive.Watch` of ``case``'s claims on ``loop`` (the case's own by
    default; a mutant's is read against the case's claims and its projection sets), for ``properties``.

    Cached by the case, the loop and the properties, so one compiled library serves every draw.

    Returns
    -------
    Watch
        The quadratures of every inequality the properties read (:func:`quadrature_names`) and the
        monitor of those of them it can read at every step (:data:`WATCHED`); its labels are
        ``"property|signal"``, the signal named as along samples (``bounded|s_eps``, ``rate@G2|V'``);
        the in_sets labels carry the estimate and the side (``in_sets|Phihat upper``).
    """
    loop = case.loop if loop is None else loop
    wanted = tuple(properties)
    key = (id(case), id(loop), wanted)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is case and hit[1] is loop:
        return hit[2]
    laws = {}
    for name in wanted:
        if property_parts(name)[0] != "in_sets":
            law = case.dissipation_of(name)
            laws.setdefault(law.id, law)
    n_x, n_p = len(loop.states), len(loop.parameters)
    t = casadi.SX.sym("t")
    p = casadi.SX.sym("p", n_p)
    # quadratures, on (t, x, p): D then S of each inequality
    x = casadi.SX.sym("x", n_x)
    at_x = _Names(loop, t, x, p)
    integrands, names_q, switches = [], [], []
    for law in laws.values():
        dissipated, supplied, _ = _rates(case, at_x, law)
        integrands += [dissipated, supplied]
        names_q += quadrature_names(law.id)
        rates, signals = law.names
        switches += [_sympy_value(case, loop, n) for n in (*rates, *signals, *(("V",) if law.decay else ()))]
    quadratures = casadi.Function(f"{loop.name}_quadratures", [t, x, p], [casadi.vertcat(*integrands)],
                                  ["t", "x", "p"], ["q"]) if integrands else None
    # monitor, on (t, [x; D_1; S_1; ...], p)
    z = casadi.SX.sym("x", n_x + len(integrands))
    names = _Names(loop, t, z[:n_x], p)
    index = {law_id: n_x + 2 * k for k, law_id in enumerate(laws)}
    pairs, labels = [], []
    for name in (n for n in wanted if _watched(case, n)):
        base, _ = property_parts(name)
        if base == "in_sets":  # the case's own sets (a mutant is held to the law's)
            for estimate, (lower, upper) in case.loop.projection.items():
                value = names.by_name[str(estimate)]
                pairs += [(value, names.expression(upper)), (names.expression(lower), value)]
                labels += [f"{name}|{estimate} upper", f"{name}|{estimate} lower"]
            continue
        law = case.dissipation_of(name)
        D, S = z[index[law.id]], z[index[law.id] + 1]
        V = names.by_name["V"]
        if base == "lyapunov":
            pairs.append((V, casadi.SX(0.0)))
            labels.append(f"{name}|V")
        elif base == "dissipation":
            text = " + ".join([f"{rate} {signal}^2" for rate, signal in law.rates]
                              + ([f"{law.decay} V"] if law.decay is not None else []))
            pairs.append((V + D, S))
            labels.append(f"{name}|V + int({text})")
        elif base == "bounded":
            grouped = {}
            for term in lyapunov_terms(loop):
                grouped[term.label] = grouped.get(term.label, 0) + term.expression
            for label, expression in grouped.items():
                pairs.append((names.expression(expression), S))
                labels.append(f"{name}|{label}")
        elif base == "rate":
            function, operations = rate_function(loop)
            rate, size_bound = function(t, z[:n_x], p)
            dissipated, supplied, size = _rates(case, names, law)
            rounding = (operations * UNIT_ROUNDOFF * size_bound
                        + (operations + 4 * len(law.rates) + 8) * UNIT_ROUNDOFF * size)
            pairs.append((rate, supplied - dissipated + rounding))
            labels.append(f"{name}|V'")
    monitor = None
    if pairs:
        monitor = casadi.Function(f"{loop.name}_monitor", [t, z, p],
                                  [casadi.vertcat(*[f for f, _ in pairs], *[g for _, g in pairs])], ["t", "x", "p"],
                                  ["m"])
    watch = Watch(quadratures, tuple(names_q), monitor, tuple(labels),
                  tuple(s for s in switches if not sp.sympify(s).is_number))
    _CACHE[key] = (case, loop, watch)
    return watch


def monitor_extremes(run) -> dict:
    """``{label: (gap, time, f, g)}`` of a watched run (empty for any other)."""
    return dict(run.metadata.get("monitor", {}))


def has_integrals(run, law_id: str) -> bool:
    """Whether ``run`` carries the integrals of inequality ``law_id`` (:func:`quadrature_names`)."""
    return all(name in run.signals for name in quadrature_names(law_id))


def integrals(run, law_id: str) -> tuple:
    """``(D(t), S(t))`` of inequality ``law_id`` at the samples of a watched run."""
    return tuple(np.asarray(run[name], dtype=float) for name in quadrature_names(law_id))
