"""Property checks that follow from a case's proved claim, with tolerances from each run's numerics.

A case declares its proved rate inequality (:class:`~dzsym.derive.case.Dissipation`,
``V' <= -k_d s_eps^2`` for W1, T1 and T2, Sato's S1 for law S). Every property below is a
consequence of it and of the form of ``V`` (a sum of nonnegative terms), checked along a run as
numbers; every :class:`PropertyResult` names the proof step it comes from (``source``), its margin
(how far the run is from violating it) and the run's estimated numerical error.

Notes
-----
Write ``D(t) = int_0^t sum_i rate_i signal_i^2`` (dissipated) and ``S(t) = gain^2 int_0^t supply^2``
(supplied; zero except for law S). The claim integrated from 0 to t gives

- **dissipation**: ``V(t) + D(t) <= V(0) + S(t)`` for every sample ``t > 0`` (W1/T1/T2 integrated;
  Sato's S2 for law S);
- **lyapunov**: ``V(t) <= V(0)`` (``D >= 0``; only without a supply);
- **bounded** (level sets): every term of ``V`` is ``>= 0``, so each term is ``<= V(0) + S(t)``:
  ``s_eps^2/(2 b m) <= V(0)`` gives ``|s_eps| <= sqrt(2 b m V(0))``, and so on for every estimate
  and observer error (:func:`lyapunov_terms` reads the terms from the loop's ``V`` output). A NaN or
  infinite term violates it;
- **energy**: ``D(T) <= V(0) + S(T)``, i.e. ``int_0^T s_eps^2 <= V(0)/k_d``: the finite-horizon
  consequence of ``s_eps -> 0`` (Barbalat) and so of ``x_tilde -> Omega_eps``;
- **in_sets**: every projected estimate inside its set (projection is exact: both integrators clip).
- **rate**: the claim itself at every sample, ``V'(t, x(t)) <= -sum_i rate_i signal_i^2 + supply``,
  with ``V'`` by the chain rule through the loop's own right-hand side (:mod:`dzsym.testing.rate`):
  no step-size error, only rounding (bounded there), so it holds on a correct law to the last
  digit and sees any cross term a mistyped law leaves in ``V'`` at the first sample where it
  outweighs the claim's slack. The integrated forms above are its consequences along the run.
- **dissipation_windows**: the same over every window, ``V(t2) + int_t1^t2 ... <= V(t1)`` (so ``V``
  nonincreasing). It follows from the claim too, but it is attained with equality wherever the
  dissipated signal is zero (``s_eps = 0`` in the boundary layer: ``V`` constant), so a fixed-step
  run can refute it, never confirm it: along correct laws its margin is a small negative number
  within the numerical error (``inconclusive``). No bundled case claims it; the teeth tests use it
  to catch a mutant whose ``V`` rises and falls back (a projection set excluding the truth).

The time to enter ``2 Omega_eps`` is measured (:func:`omega_eps_entry`), not checked: the proofs
give no rate of convergence, so no horizon can be claimed.

Each check compares two signals sample by sample, ``f(t) <= g(t)``; ``measured`` and ``allowed``
are ``f`` and ``g`` at the worst sample and ``margin = min_t (g - f)`` (negative: the run violates the
inequality). Samples at ``t = 0``, where the integrated inequality is the identity ``V(0) <= V(0)``,
are left out. ``allowed`` includes a rounding floor, :data:`ROUNDING_ULPS` ulps of the scale per
sample (the trapezoid sums accumulate one rounding per sample; ``V`` is a sum of a few rounded terms).

**Numerical error.** The same draw is run twice (:func:`check_draw`). By default with the compiled
adaptive integrator at two tolerances (``rtol, atol`` and both ten times smaller, on the same
samples; the integrals ``D``, ``S`` integrated as states and every pointwise side watched at each
accepted step, :mod:`dzsym.testing.running`): the error estimate is the largest change of the slack
between the two runs, over the samples and of each watched minimum; check_draw's Notes say why
that bounds the coarse run's error up to the factor 1/(1 - 1/10). With ``method="rk4"`` at ``dt``
and ``dt/2``; the error estimate is ``max_t |(g - f)_dt - (g - f)_dt/2|`` over the coarse samples,
which bounds the change of the margin between the two steps (``|min a - min b| <= max |a - b|``).
Richardson: for a method of order ``p`` the coarse run's error is ``2^p/(2^p - 1)`` times that
difference, at most 2 for any ``p >= 1`` (RK4 is only first or second order across the
sat/sgn/dead-zone/projection switches). In both, :data:`SAFETY_FACTOR` = 4 doubles that again
because one pair of runs is not yet in the asymptotic regime. The margin of a single RK4 step's
extreme is not used as its own error estimate: the switches are crossed at phases that change with
the step, so the worst sample jumps (we measured law W's largest rise of ``V`` as 1.2e-6, 3.3e-5
and 2.8e-6 at dt, dt/2, dt/4 on one draw); the adaptive integrator locates each switch instead.

Outcomes: ``holds`` when ``margin >= 0``; ``inconclusive`` when it fails by less than the tolerance
(``-tolerance <= margin < 0``: the run cannot tell a violation from its own numerical error; never a
pass, :func:`check_draw` reruns it finer); ``violated`` when it fails by more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import sympy as sp

from dzsym.derive.case import property_parts, property_terms
from dzsym.errors import IntegratorStalled, ModelError, SimulationError
from dzsym.model.filtered_error import omega_eps_bounds
from dzsym.simulate.integrate import MEMORY_LIMIT, adaptive_for, at_states, simulate
from dzsym.testing.draws import state_points
from dzsym.testing.rate import UNIT_ROUNDOFF, rate_along_run
from dzsym.testing.running import has_integrals, integrals, monitor_extremes, offset, property_of, watch_for
from dzsym.testing.terms import LyapunovTerm, lyapunov_terms

__all__ = [
    "CHECKS",
    "CHECK_ATOL",
    "CHECK_METHODS",
    "CHECK_RTOL",
    "CHECK_SAMPLES",
    "CONFIRM_DIGITS",
    "HOLDS",
    "INCONCLUSIVE",
    "OUTCOMES",
    "ROUNDING_ULPS",
    "SAFETY_FACTOR",
    "STATE_COUNT",
    "STEP_BUDGET",
    "TOLERANCE_RATIO",
    "VIOLATED",
    "DrawCheck",
    "LyapunovTerm",
    "Measurement",
    "PropertyResult",
    "check_case",
    "check_draw",
    "check_rate_at_states",
    "check_run",
    "combine_outcomes",
    "lyapunov_terms",
    "omega_eps_entry",
    "rate_excess",
    "relative_margin",
    "step_budget",
]

HOLDS, INCONCLUSIVE, VIOLATED = "holds", "inconclusive", "violated"
#: Every check :func:`check_draw` knows: a case's claimed ones (PROPERTY_NAMES of dzsym.derive.case)
#: and ``dissipation_windows``, the windowed form, which no bundled case claims (see the notes).
CHECKS = ("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate", "dissipation_windows", "ultimate")
#: The three outcomes, best first.
OUTCOMES = (HOLDS, INCONCLUSIVE, VIOLATED)
#: Tolerance = SAFETY_FACTOR x the estimated numerical error (see the module notes for the reason).
SAFETY_FACTOR = 4.0
#: Rounding floor of ``allowed``: this many ulps of the scale, per sample of the run.
ROUNDING_ULPS = 4.0
#: Points per spread that :func:`check_rate_at_states` reads the rate at: one evaluation of the
#: mapped CasADi rate each, about 5 ms per thousand on the bundled loops, so thousands are cheap.
STATE_COUNT = 4000
#: Digits at which :func:`rate_excess` re-evaluates a violation found at a sampled state.
CONFIRM_DIGITS = 30


@dataclass(frozen=True)
class PropertyResult:
    """The outcome of one property check along one run (or a pair of runs at ``dt`` and ``dt/2``).

    Parameters
    ----------
    name : str
        ``bounded``, ``in_sets``, ``lyapunov``, ``dissipation`` or ``energy``.
    outcome : str
        ``holds``, ``inconclusive`` or ``violated`` (:data:`OUTCOMES`).
    measured, allowed : float
        The two sides of the inequality ``measured <= allowed`` at the worst sample.
    margin : float
        ``min_t (allowed - measured)``: negative when the run violates the inequality.
    error : float
        The estimated numerical error of the margin (NaN: not estimated, a single run).
    tolerance : float
        ``SAFETY_FACTOR * error``: a failure within it is ``inconclusive``.
    source : str
        The proof step the property comes from (``"W1: V' <= -k_d s_eps^2, integrated from 0 to t"``).
    scale : float
        The natural size of the inequality (``V(0)`` plus any supply): ``margin / scale`` compares
        draws (:func:`relative_margin`).
    time : float
        The time of the worst sample.
    signal : str
        The signal (or term of ``V``) where the worst sample was found.
    detail : str
    dt : float
        The step of the run ``measured`` comes from.
    """

    name: str
    outcome: str
    measured: float
    allowed: float
    margin: float
    error: float = float("nan")
    tolerance: float = float("nan")
    source: str = ""
    scale: float = 1.0
    time: float = float("nan")
    signal: str = ""
    detail: str = ""
    dt: float = float("nan")

    @property
    def holds(self) -> bool:
        """Whether the outcome is ``holds`` (``inconclusive`` is not a pass)."""
        return self.outcome == HOLDS

    def __str__(self):
        where = f" ({self.signal} at t = {self.time:.4g} s)" if self.signal and math.isfinite(self.time) else ""
        numerics = (f"; numerical error {self.error:.3g}, tolerance {self.tolerance:.3g} ({SAFETY_FACTOR:g}x)"
                    if math.isfinite(self.error) else "; numerical error not estimated (one run)")
        return (f"{self.name}: {self.outcome.upper() if self.outcome != HOLDS else HOLDS}, margin "
                f"{self.margin:.4g}{numerics}; measured {self.measured:.6g} vs allowed {self.allowed:.6g}{where}"
                f" [from {self.source}]. {self.detail}").rstrip()

    def as_dict(self) -> dict:
        """The result as JSON-ready data."""
        return {"outcome": self.outcome, "holds": self.holds, "measured": self.measured, "allowed": self.allowed,
                "margin": self.margin, "error": self.error, "tolerance": self.tolerance, "source": self.source,
                "scale": self.scale, "time": self.time, "signal": self.signal, "detail": self.detail, "dt": self.dt}


@dataclass(frozen=True)
class Measurement:
    """A measured figure of a run that the proofs bound by no number (not a pass or fail)."""

    name: str
    value: float
    detail: str = ""

    def __str__(self):
        return f"{self.name}: {self.value:.4g}. {self.detail}"


def relative_margin(result: PropertyResult) -> float:
    """``margin / scale``: comparable across draws and properties (the targeted search minimises it)."""
    if not math.isfinite(result.margin):
        return -math.inf if math.isnan(result.margin) or result.margin < 0 else math.inf
    return result.margin / max(result.scale, 1e-300)


def combine_outcomes(outcomes) -> str:
    """The worst of several outcomes (``violated`` > ``inconclusive`` > ``holds``)."""
    worst = HOLDS
    for outcome in outcomes:
        if OUTCOMES.index(outcome) > OUTCOMES.index(worst):
            worst = outcome
    return worst


#: lambdify's namespaces: dzsym's own functions, then numpy. The module itself rather than the name
#: "numpy": for the name, sympy runs ``from numpy import *``, which imports numpy.f2py, numpy.testing and
#: unittest (a quarter of a second of every `dzsym simulate`); with the module, the same NumPyPrinter
#: prints the same code and lambdify imports each function it names from numpy.
_NUMERIC = [{"sat": lambda c: np.clip(c, -1.0, 1.0), "Heaviside": lambda c, h0=0.5: np.heaviside(c, h0)}, np]
_TERM_CACHE: dict = {}
_VALUE_CACHE: dict = {}


def _term_values(loop, run) -> dict:
    """``{label: values}`` of the terms of ``V`` along ``run`` (numpy, from the run's states and parameters)."""
    key = id(loop)
    hit = _TERM_CACHE.get(key)
    if hit is None or hit[0] is not loop:
        terms = lyapunov_terms(loop)
        symbols = (loop.time, *loop.states, *loop.parameters)
        functions = [(t.label, sp.lambdify(symbols, t.expression, modules=_NUMERIC)) for t in terms]
        hit = (loop, functions)
        _TERM_CACHE[key] = hit
    arguments = [run.t, *(np.asarray(run[s]) for s in loop.state_names),
                 *(np.full_like(run.t, run.parameters[p]) for p in loop.parameter_names)]
    values = {}
    for label, function in hit[1]:
        value = np.broadcast_to(np.asarray(function(*arguments), dtype=float), run.t.shape)
        values[label] = values.get(label, 0.0) + value if label in values else value
    return values


def _coefficients(loop) -> list:
    """The coefficients of the terms of ``V`` as functions of the loop's parameters (cached by loop)."""
    key = ("coefficients", id(loop))
    hit = _TERM_CACHE.get(key)
    if hit is None or hit[0] is not loop:
        hit = (loop, [sp.lambdify(loop.parameters, term.coefficient, modules=_NUMERIC) for term in lyapunov_terms(loop)])
        _TERM_CACHE[key] = hit
    return hit[1]


def _level_bounds(loop, run, level) -> list:
    """``["|s_eps| <= 23.9", ...]``: the bound ``|base| <= sqrt(level / c)`` each term ``c base^2`` of V implies."""
    values = [run.parameters[p] for p in loop.parameter_names]
    out = []
    for term, coefficient_of in zip(lyapunov_terms(loop), _coefficients(loop)):
        coefficient = float(coefficient_of(*values))
        if term.core is not None:
            out.append(_core_bound(term.core, max(level, 0.0) / coefficient))
            continue
        base = term.label if term.label in loop.outputs else f"{term.label} - (its true value)"
        out.append(f"|{base}| <= {math.sqrt(max(level, 0.0) / coefficient):.4g}")
    return out


def _core_bound(core, bound: float) -> str:
    """What ``core <= bound`` says of a state: for ``1 - cos(b)``, the lower bound ``1 - cos b >= 0`` inverted
    on the well around ``b = 0`` (``|b| <= acos(1 - bound)`` while ``bound < 2``); else the term itself."""
    argument = _one_minus_cos(core)
    if argument is not None:
        if bound < 2:
            return f"|{argument}| <= {math.acos(1 - bound):.4g} (in the well around {argument} = 0)"
        return f"{core} <= {bound:.4g} (the level set leaves the well around {argument} = 0)"
    return f"{core} <= {bound:.4g}"


def _one_minus_cos(core):
    """``b`` when ``core`` is ``1 - cos(b)``, else ``None``."""
    core = sp.sympify(core)
    if core.is_Add and len(core.args) == 2 and sp.S.One in core.args:
        (other,) = [a for a in core.args if a != sp.S.One]
        if other.could_extract_minus_sign() and isinstance(-other, sp.cos):
            return (-other).args[0]
    return None


# -- the checks, as profiles f(t) <= g(t) ---------------------------------------------------------
@dataclass(frozen=True)
class _Profile:
    """``f(t) <= g(t)`` at the samples ``t`` of one run, per named signal: the shape of every check."""

    name: str
    t: np.ndarray
    sides: dict  # {signal: (f, g)}
    source: str
    scale: float
    detail: str = ""
    exact: bool = False
    from_first: int = 1  # the first sample checked (0: include t = 0)
    constants: tuple = (0.0, 0.0)  # (V(0), rounding floor): what a watched run's monitor left out of g

    def slack(self) -> dict:
        """``{signal: g - f}`` from ``from_first`` on (NaN or infinity counts as -inf: violated)."""
        out = {}
        for label, (f, g) in self.sides.items():
            gap = np.asarray(g, dtype=float) - np.asarray(f, dtype=float)
            gap = np.broadcast_to(gap, self.t.shape)[self.from_first:]
            out[label] = np.where(np.isfinite(gap), gap, -np.inf)
        return out

    def worst(self):
        """``(margin, signal, index, measured, allowed)`` at the worst sample."""
        best = (np.inf, "", 0, np.nan, np.nan)
        for label, gap in self.slack().items():
            if not gap.size:
                continue
            i = int(np.argmin(gap))
            if gap[i] < best[0] or not best[1]:
                f, g = self.sides[label]
                k = i + self.from_first
                best = (float(gap[i]), label, k, float(np.broadcast_to(f, self.t.shape)[k]),
                        float(np.broadcast_to(g, self.t.shape)[k]))
        return best if best[1] else (np.inf, "", 0, 0.0, 0.0)


def _cumulative_trapezoid(t, y):
    out = np.zeros_like(np.asarray(y, dtype=float))
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))
    return out


def _value(case, run, name):
    """A rate or gain of the dissipation inequality along ``run``: a loop parameter, or a property value.

    A property value may be an expression of the loop's parameters, the other (numeric) property
    values and the run's signals (law S's ``h`` at the largest value its HJI condition allows;
    theorem 1's observer rate ``-|Psi_k| P_j B_j(x)``, which depends on the state): it is evaluated at
    the run's parameters, sample by sample where it depends on a signal (an array then).
    """
    if name in run.parameters:
        return float(run.parameters[name])
    if name not in case.property_values:
        raise ModelError(f"case {case.name!r}: {name!r} is neither a parameter of the run nor in property_values")
    key = (id(case), name, tuple(run.parameters))
    hit = _VALUE_CACHE.get(key)
    if hit is None or hit[0] is not case:  # lambdified once per case and parameter names, not per run
        value = sp.sympify(case.property_values[name])
        numbers = {k: v for k, v in case.property_values.items() if not sp.sympify(v).free_symbols}
        value = value.xreplace({s: numbers[str(s)] for s in value.free_symbols
                                if str(s) in numbers and str(s) not in run.parameters})
        free = sorted(value.free_symbols, key=str)
        parameters = [s for s in free if str(s) in run.parameters]
        signals = [s for s in free if str(s) not in run.parameters]
        unknown = [str(s) for s in signals if str(s) not in run.names and str(s) != "t"]
        if unknown:
            raise ModelError(f"case {case.name!r}: property value {name} = {case.property_values[name]} depends on "
                             f"{unknown}, which are neither parameters nor signals of the run")
        function = sp.lambdify([*parameters, *signals], value, modules=_NUMERIC)
        hit = (case, function, tuple(map(str, parameters)), tuple(map(str, signals)))
        if len(_VALUE_CACHE) > 256:
            _VALUE_CACHE.clear()
        _VALUE_CACHE[key] = hit
    _, function, parameters, signals = hit
    numbers = [float(run.parameters[p]) for p in parameters]
    if not signals:
        return float(function(*numbers))
    arrays = [run.t if s == "t" else np.asarray(run[s], dtype=float) for s in signals]
    return np.broadcast_to(np.asarray(function(*numbers, *arrays), dtype=float), run.t.shape)


def _rate_terms(case, run, law=None):
    """``(dissipated, supplied, magnitude)`` at every sample of the rate inequality ``law`` (the case's
    first by default): ``sum rate_i signal_i^2 + decay V``, ``gain^2 supply^2 + offset`` and the sum of
    the terms' magnitudes (for a rounding bound)."""
    law = case.dissipations[0] if law is None else law
    dissipated, magnitude = np.zeros_like(run.t), np.zeros_like(run.t)
    for rate, signal in law.rates:
        term = _value(case, run, rate) * np.asarray(run[signal], dtype=float) ** 2
        dissipated, magnitude = dissipated + term, magnitude + np.abs(term)
    if law.decay is not None:
        term = _value(case, run, law.decay) * np.asarray(run["V"], dtype=float)
        dissipated, magnitude = dissipated + term, magnitude + np.abs(term)
    supplied = np.zeros_like(run.t)
    if law.supply:
        gain, signal = law.supply
        supplied = _value(case, run, gain) ** 2 * np.asarray(run[signal], dtype=float) ** 2
    if law.offset is not None:
        supplied = supplied + _value(case, run, law.offset)
    return dissipated, supplied, magnitude + np.abs(supplied)


def _dissipated_text(law) -> str:
    terms = [f"{rate} {signal}^2" for rate, signal in law.rates]
    if law.decay is not None:
        terms.append(f"{law.decay} V")
    return " + ".join(terms)


def _supplied_text(law) -> str:
    """`` + d0 t + gamma^2 int w^2``: what the inequality supplies, integrated from 0 to t."""
    text = f" + {law.offset} t" if law.offset is not None else ""
    return text + (f" + {law.supply[0]}^2 int {law.supply[1]}^2" if law.supply else "")


def _integrals(case, run, terms, law=None):
    """``(D(t), S(t), rates text)``: dissipated and supplied integrals of the rate inequality ``law``, from
    its :func:`_rate_terms` along ``run``."""
    law = case.dissipations[0] if law is None else law
    dissipated, supplied, _ = terms
    if has_integrals(run, law.id):  # integrated by the adaptive integrator, under its error control
        D, S = integrals(run, law.id)
        return D, S, _dissipated_text(law)
    return _cumulative_trapezoid(run.t, dissipated), _cumulative_trapezoid(run.t, supplied), _dissipated_text(law)


def _comparison_bound(case, run, law, V0, terms):
    """``(B(t), c, d)``: the comparison lemma's bound on ``V`` for ``V' <= -c V + d + g(t)``.

    ``g = gain^2 supply^2 - sum rate_i signal_i^2`` (the inequality's other terms), so ``V(t) <= B(t) =
    V(0) e^{-c t} + (d/c)(1 - e^{-c t}) + int_0^t e^{-c (t - tau)} g(tau) dtau``; the integral is the
    trapezoid rule on the run's samples, exact for ``g = 0`` (then ``B`` is the closed form).
    """
    c = _value(case, run, law.decay)
    d = _value(case, run, law.offset) if law.offset is not None else 0.0
    if np.ndim(c) or np.ndim(d):
        raise ModelError(f"case {case.name!r}: the decay rate {law.decay} and offset {law.offset} of {law.id} "
                         "must be numbers along a run (expressions of the parameters), not signals")
    c, d = float(c), float(d)
    if not c > 0:
        raise ModelError(f"case {case.name!r}: the decay rate {law.decay} of {law.id} is {c:g} on this run; "
                         "the comparison lemma needs c > 0")
    t = run.t - run.t[0]
    decay = np.exp(-c * t)
    closed = V0 * decay + (d / c) * (1.0 - decay)
    dissipated, supplied, _ = terms
    g = supplied - dissipated + c * np.asarray(run["V"], dtype=float) - d  # the other terms only
    rest = np.zeros_like(t)
    for k in range(1, t.size):
        step = t[k] - t[k - 1]
        factor = math.exp(-c * step)
        rest[k] = factor * rest[k - 1] + 0.5 * step * (factor * g[k - 1] + g[k])
    return closed + rest, c, d


def _rounding(scale, samples) -> float:
    return ROUNDING_ULPS * np.finfo(float).eps * max(scale, 1.0) * (samples + 16)


def _projection_source(case) -> str:
    where = case.projection_source or case.source
    return f"the projection of the update laws ({where}): estimates start inside their sets and stop at an edge"


def _profiles(case, run, properties, loop=None) -> dict:
    """``{property: _Profile}`` for ``properties`` along ``run`` (a run of ``loop``, the case's by default).

    A name ``"rate@G2"`` reads the rate inequality whose claim id is ``G2``; a plain name the first.
    """
    loop = case.loop if loop is None else loop
    t = run.t
    out = {}
    V = np.asarray(run["V"], dtype=float) if "V" in run else None
    computed = {}
    # one rounding per sample, and one per accepted step where a monitor read the run
    steps = int(run.metadata.get("adaptive", {}).get("accepted_steps", 0)) if monitor_extremes(run) else 0
    for name in properties:
        base, _ = property_parts(name)
        if base == "in_sets":
            sets = dict(run.metadata.get("projection", {}))
            sides = {}
            for estimate, (lower, upper) in sets.items():
                values = np.asarray(run[estimate], dtype=float)
                sides[f"{estimate} <= {upper:g}"] = (values, np.full_like(t, upper))
                sides[f"{lower:g} <= {estimate}"] = (np.full_like(t, lower), values)
            out[name] = _Profile(name, t, sides, _projection_source(case), 1.0,
                                 f"sets {sets}" if sets else "the law has no projected estimates", exact=True,
                                 from_first=0)
            continue
        law = case.dissipation_of(name)
        if law.id not in computed:
            terms = _rate_terms(case, run, law)
            computed[law.id] = (terms, *_integrals(case, run, terms, law))
        rate_terms, D, S, text = computed[law.id]
        claim = law.claim + (f" ({law.source})" if law.source else "")
        V0 = float(V[0])
        scale = abs(V0) + abs(float(S[-1]))
        floor = _rounding(scale, t.size + steps)
        supply = _supplied_text(law)
        if base == "lyapunov":
            out[name] = _Profile(name, t, {"V": (V, V0 + floor)}, f"{claim}, so V' <= 0 and V(t) <= V(0)",
                                 scale, f"V(0) = {V0:.6g}")
        elif base == "dissipation":
            out[name] = _Profile(name, t, {"V + int(" + text + ")": (V + D, V0 + S + floor)},
                                 f"{claim}, integrated from 0 to t: V(t) + int({text}) <= V(0){supply}",
                                 scale, f"V(0) = {V0:.6g}, int over the run {D[-1]:.6g}"
                                 + (f", supplied {S[-1]:.6g}" if law.grows else ""))
        elif base == "dissipation_windows":
            W = V + D - S
            earlier = np.concatenate([[np.inf], np.minimum.accumulate(W)[:-1]])
            zero = law.rates[0][1] if law.rates else "V"
            out[name] = _Profile(name, t, {"V + int(" + text + ")": (W, earlier + floor)},
                                 f"{claim}, integrated over every window [t1, t2]: V(t2) + int_t1^t2({text}) "
                                 f"<= V(t1){' + supplied' if law.grows else ''}", scale,
                                 f"V(0) = {V0:.6g}; attained with equality where {zero} = 0, so a "
                                 "fixed-step run can refute it but not confirm it")
        elif base == "rate":
            along = rate_along_run(loop, run)
            dissipated, supplied, size = rate_terms
            bound = supplied - dissipated
            rounding = along.rounding + (along.operations + 4 * len(law.rates) + 8) * UNIT_ROUNDOFF * size
            out[name] = _Profile(name, t, {"V'": (along.rate, bound + rounding)},
                                 f"{claim}, at every sample: V'(t, x(t)) by the chain rule through the loop's "
                                 "right-hand side", max(float(np.max(np.abs(along.rate))), 1e-300),
                                 f"V' exact up to rounding ({along.operations} operations; allowed includes "
                                 f"n u M, at most {float(np.max(rounding)):.3g})", exact=True, from_first=0)
        elif base == "energy":
            signals = ", ".join(signal for _, signal in law.rates) or "V"
            out[name] = _Profile(name, t[-1:], {f"int_0^T({text})": (D[-1:], V0 + S[-1:] + floor)},
                                 f"{claim}, integrated over the run: int_0^T({text}) <= V(0){supply} "
                                 f"(the finite-horizon form of {signals} -> 0)" if not law.grows else
                                 f"{claim}, integrated over the run: int_0^T({text}) <= V(0){supply}", scale,
                                 f"T = {t[-1]:g} s, V(0) = {V0:.6g}", from_first=0)
        elif base == "ultimate":
            bound, c, d = _comparison_bound(case, run, law, V0, rate_terms)
            out[name] = _Profile(name, t, {"V": (V, bound + floor)},
                                 f"{claim}, by the comparison lemma: V(t) <= V(0) e^(-{law.decay} t) + "
                                 f"({law.offset or 0}/{law.decay})(1 - e^(-{law.decay} t))"
                                 + (" + int e^(-c(t - tau)) (the other terms)" if law.rates or law.supply else ""),
                                 scale + abs(d / c),
                                 f"V(0) = {V0:.6g}, {law.decay} = {c:.6g}, {law.offset or 'offset'} = {d:.6g}: "
                                 f"the ultimate bound {law.offset or 0}/{law.decay} = {d / c:.6g}; its level sets "
                                 f"bound {', '.join(_level_bounds(loop, run, d / c))}")
        elif base == "bounded":
            terms = _term_values(loop, run)
            if law.decay is not None:
                level, _, _ = _comparison_bound(case, run, law, V0, rate_terms)
                ceiling = float(np.max(level))
                bounds = _level_bounds(loop, run, ceiling)
                out[name] = _Profile(name, t, {label: (value, level + floor) for label, value in terms.items()},
                                     f"{claim}, so by the comparison lemma V(t) <= V(0) e^(-{law.decay} t) + "
                                     f"({law.offset or 0}/{law.decay})(1 - e^(-{law.decay} t)), and every term of V "
                                     "is >= 0: each term is below that bound (level sets)", scale,
                                     f"V(0) = {V0:.6g}; the level sets bound {', '.join(bounds)}")
            else:
                bounds = _level_bounds(loop, run, V0 + float(S[-1]))
                below = f"V(0){supply}" if law.grows else "V(0)"
                out[name] = _Profile(name, t, {label: (value, V0 + S + floor) for label, value in terms.items()},
                                     f"{claim}, so V(t) <= {below}, and every term of V is >= 0: each term "
                                     f"<= {below} (level sets)", scale,
                                     f"V(0) = {V0:.6g}; the level sets bound {', '.join(bounds)}")
        else:
            raise ModelError(f"unknown property {name!r}; known: {', '.join(CHECKS)}")
        if not out[name].exact:  # what a monitor leaves out of g (running.offset)
            out[name] = replace(out[name], constants=(V0, floor))
    return out


def _watched(profile: _Profile, extremes) -> dict:
    """``{signal: (margin, time, measured, allowed)}`` the monitor found for ``profile``'s property at the
    accepted steps of a watched run (empty otherwise), its left-out constants added back."""
    V0, floor = profile.constants
    found = {}
    for label, (gap, time, f, g) in (extremes or {}).items():
        if property_of(label) == profile.name:
            c = offset(label, V0, floor)
            found[label.split("|", 1)[1]] = (gap + c, time, f, g + c)
    return found


def _single(profile: _Profile, dt: float, extremes=None) -> PropertyResult:
    margin, signal, index, measured, allowed = profile.worst()
    time = float(profile.t[index]) if profile.t.size else np.nan
    for label, (gap, when, f, g) in _watched(profile, extremes).items():
        if gap < margin:  # the worst of an accepted step between the samples
            margin, signal, time, measured, allowed = gap, label, when, f, g
    outcome = HOLDS if margin >= 0 else VIOLATED
    error = 0.0 if profile.exact else float("nan")
    return PropertyResult(profile.name, outcome, measured, allowed, margin, error, 0.0 if profile.exact else error,
                          profile.source, profile.scale, time, signal, profile.detail, dt)


def _decide(margin, tolerance) -> str:
    if margin >= 0:
        return HOLDS
    if math.isfinite(tolerance) and -margin <= tolerance:
        return INCONCLUSIVE
    return VIOLATED


def _paired(coarse: _Profile, fine: _Profile, dt: float, extremes=None, probe: _Profile | None = None) -> PropertyResult:
    """The coarse run's result with the error estimated from the fine run (samples every other step, or
    the same samples for two tolerances); with a watched coarse run, also the change of the slack at
    the time of each monitored minimum, read on the fine run there (``probe``: its samples at those times)."""
    result = _single(coarse, dt, extremes)
    if coarse.exact:
        return result
    slack_c, slack_f = coarse.slack(), fine.slack()
    error = 0.0
    for label, gap in slack_c.items():
        other = slack_f[label]
        if coarse.t.size == 1:
            matched = other[-1:]
        else:
            matched = other[1::2] if other.size == 2 * gap.size else other[: gap.size]
        if matched.shape != gap.shape:
            raise ModelError("the fine run's samples do not line up with the coarse run's")
        with np.errstate(invalid="ignore"):
            difference = np.abs(gap - matched)
        difference = np.where(np.isfinite(difference), difference, np.inf)
        error = max(error, float(np.max(difference)) if difference.size else 0.0)
    # Not the change of the minimum itself: the two runs step at different times, and a minimum at the
    # first step after t = 0 (V(0) - V(t) -> 0 there) moves with where that step lands, not with the error.
    slack_p = probe.slack() if probe is not None else {}
    for label, (gap, when, *_) in _watched(coarse, extremes).items():
        at = np.flatnonzero(probe.t[probe.from_first:] == when) if probe is not None else []
        if label not in slack_p or not len(at):
            raise ModelError(f"the fine run was not read at the coarse run's worst step ({label} at t = {when!r})")
        difference = abs(gap - float(slack_p[label][at[0]]))
        error = max(error, difference if math.isfinite(difference) else math.inf)
    tolerance = SAFETY_FACTOR * error
    return replace(result, outcome=_decide(result.margin, tolerance), error=error, tolerance=tolerance)


# -- entry points -------------------------------------------------------------------------------
def check_run(case, run, *, properties=None, loop=None) -> dict:
    """The case's claimed properties (or ``properties``) on one run, without a numerical-error estimate.

    Every failure is ``violated`` here (one run has no error estimate): use :func:`check_draw` to
    rerun at ``dt/2`` and tell numerical error from a violation.
    """
    wanted = case.properties if properties is None else properties
    extremes = monitor_extremes(run)
    return {name: _single(profile, run.dt, extremes) for name, profile in _profiles(case, run, wanted, loop).items()}


def check_rate_at_states(case, draw, *, loop=None, count: int = STATE_COUNT, spreads=None,
                         seed: int = 0) -> PropertyResult:
    """The case's ``rate`` claim read at ``count`` points per spread of ``draw``'s state space, the worst.

    The rate inequality is pointwise: a proof of it covers every state, not only those a run visits,
    and a run of an adaptive law with a boundary layer spends most of its time inside the layer
    (``s_eps = 0``), where every term a mistyped update law or observer correction adds to ``V'``
    vanishes. Here ``V'`` is read, exactly as along a run (the chain rule through the loop's own
    right-hand side, :mod:`dzsym.testing.rate`), at points drawn by
    :func:`~dzsym.testing.draws.state_points`: the states in their boxes widened by each of
    ``spreads`` (the case's :attr:`~dzsym.derive.case.Case.state_spreads` by default), estimates in
    their sets, any time in the check horizon, at ``draw``'s parameters.
    ``loop`` is the loop to read (a mutant's) when it is not the case's own; the claim is the case's.
    The worst point's state is in the result's detail, and a violation is re-evaluated there at
    :data:`CONFIRM_DIGITS` digits (:func:`rate_excess`): one that does not stand is ``inconclusive``.
    """
    loop = case.loop if loop is None else loop
    spreads = case.state_spreads if spreads is None else spreads
    worst = None
    for k, spread in enumerate(spreads):
        t, X = state_points(case, draw, count, spread=spread, seed=seed + k)
        points = at_states(loop, t, X, parameters=draw.parameters)
        result = check_run(case, points, properties=("rate",), loop=loop)["rate"]
        if worst is None or result.margin < worst[0].margin:
            index = int(np.argmin(np.abs(t - result.time))) if math.isfinite(result.time) else 0
            where = ", ".join(f"{name}={X[i, index]:.6g}" for i, name in enumerate(map(str, loop.states)))
            worst = (result, spread, where, (float(t[index]), X[:, index].copy()))
    result, spread, where, point = worst
    detail = (f"{result.detail}; worst of {count} points at each of the spreads {', '.join(f'{x:g}' for x in spreads)}: "
              f"spread {spread:g}, at t = {result.time:.6g}, {where}")
    if result.outcome == VIOLATED:
        exact = rate_excess(case, loop, *point, parameters=draw.parameters)
        if exact > 0:
            detail += f"; confirmed at {CONFIRM_DIGITS} digits: V' - allowed = {exact:.10g}"
        else:
            return replace(result, outcome=INCONCLUSIVE, detail=f"{detail}; NOT confirmed at {CONFIRM_DIGITS} "
                           f"digits (V' - allowed = {exact:.6g}): within rounding")
    return replace(result, detail=detail)


def rate_excess(case, loop, t, state, *, parameters=None) -> float:
    """``V' - (claimed right-hand side)`` of the case's rate inequality at one point of ``loop``, evaluated
    symbolically at :data:`CONFIRM_DIGITS` digits: the re-evaluation of a violation found in floats.

    ``V'`` is ``dV/dt + grad V . f`` of the loop's own ``V`` output and right-hand side; the claim's
    rates, signals and supply are the case's, in the loop's names (a property value may be an
    expression of parameters and signals, as along a run).
    """
    law = case.dissipations[0]
    values = dict(zip(loop.parameters, loop.parameter_vector(parameters)))
    term, outputs = property_terms(case, loop)
    V = outputs["V"]
    claimed = -sum(term(rate) * term(signal) ** 2 for rate, signal in law.rates)
    if law.supply:
        gain, signal = law.supply
        claimed += term(gain) ** 2 * term(signal) ** 2
    if law.decay is not None:
        claimed += -term(law.decay) * V + (term(law.offset) if law.offset is not None else 0)
    excess = sp.diff(V, loop.time) + sum(sp.diff(V, x) * f for x, f in zip(loop.states, loop.rhs)) - claimed
    point = {loop.time: sp.Float(t, CONFIRM_DIGITS),
             **{x: sp.Float(float(v), CONFIRM_DIGITS) for x, v in zip(loop.states, state)},
             **{p: sp.Float(float(v), CONFIRM_DIGITS) for p, v in values.items()}}
    return float(sp.N(excess.xreplace(point), CONFIRM_DIGITS))


def check_case(case, run, *, properties=None, loop=None) -> dict:
    """The case's claimed properties along one run: :func:`check_run` (``{name: PropertyResult}``).

    ``loop`` is the loop the run came from when it is not the case's own (a mutant's, checked
    against the case's claims).
    """
    return check_run(case, run, properties=properties, loop=loop)


@dataclass(frozen=True)
class DrawCheck:
    """What :func:`check_draw` found: the results, the runs' steps, the simulations it took and the figures.

    ``steps`` are the RK4 steps of the runs (``(dt, dt/2)``), or for the adaptive method the spacing of
    the kept samples; ``tolerances`` the adaptive runs' ``(rtol, atol)``, coarse first (empty for RK4).
    """

    results: dict
    steps: tuple
    simulations: int
    measurements: dict = field(default_factory=dict)
    run: object = None
    method: str = "rk4"
    tolerances: tuple = ()

    @property
    def outcome(self) -> str:
        return combine_outcomes(r.outcome for r in self.results.values())


#: The methods :func:`check_draw` runs a draw with.
CHECK_METHODS = ("adaptive", "rk4")
#: The adaptive check's default tolerances (coarse run): 5th-order steps cost little more at tight
#: tolerances (steps grow as tolerance^(-1/5)), and a margin near zero needs a small error to be decided.
CHECK_RTOL, CHECK_ATOL = 1e-8, 1e-10
#: The fine run of the adaptive check has both tolerances divided by this (see check_draw's Notes).
TOLERANCE_RATIO = 10.0
#: Samples kept by an adaptive check (its trajectory, for the figures and the sample-read checks); the
#: monitor reads every accepted step whatever this is, so it sets memory, not what is checked.
CHECK_SAMPLES = 1000


#: The step attempts an adaptive check run may take, per step of the RK4 run at the law's ``horizons.dt``.
#: A Dormand-Prince attempt costs 6 right-hand sides, the RK4 pair (``dt`` and ``dt/2``) 12 per step
#: ``dt``: past 2 attempts per step the pair is the cheaper way to decide the draw. Runs that get there
#: slide on where two surfaces meet (theorem 2 sticking at ``qdot = 0``, where the LuGre observer's
#: ``|340 Zhat_2 |qdot|/(10 - 5 exp(-1e4 qdot^2)) - qdot|`` and ``|qdot|`` switch together: steps of
#: 1.6e-6 s), where one sliding surface at a time cannot follow them; an ordinary run takes a few
#: hundred to a few thousand (theorem 2 over its 3 s check horizon: about 1,400, against 60,000).
STEP_BUDGET = 2.0


def step_budget(case, t_final) -> int:
    """The step attempts an adaptive run of ``case`` over ``t_final`` may take before it counts as stalled
    (:data:`STEP_BUDGET` per RK4 step of the law's ``horizons.dt``; at least 10,000)."""
    dt = case.horizons.dt if case.horizons is not None else None
    if not dt:
        return 10_000_000
    return max(10_000, int(math.ceil(STEP_BUDGET * float(t_final) / float(dt))))


def _failed_fine(coarse_profiles, step, error, extremes):
    """No error estimate (the finer run failed): a failure cannot be told from numerical error."""
    results = {}
    for key, profile in coarse_profiles.items():
        single = _single(profile, step, extremes)
        results[key] = replace(single, outcome=HOLDS if single.holds else INCONCLUSIVE,
                               detail=f"{single.detail}; the finer run failed: {error}")
    return results


def check_draw(case, *, parameters=None, initial_state=None, t_final=None, dt=None, properties=None,
               refinements: int = 1, compiled: bool = True, pair: bool = True, method: str = "adaptive",
               rtol: float = CHECK_RTOL, atol: float = CHECK_ATOL, samples: int = CHECK_SAMPLES,
               loop=None, memory_limit: float | None = MEMORY_LIMIT) -> DrawCheck:
    """Simulate one draw twice and check the case's properties with numerical tolerances.

    Parameters
    ----------
    case : Case
    parameters, initial_state : dict, optional
        The draw (overrides of the loop's defaults, by name).
    t_final : float, optional
        The case's ``horizons.t_final`` by default.
    dt : float, optional
        RK4: the step (``horizons.dt`` by default). Adaptive: the spacing of the kept samples
        (``t_final / samples`` by default).
    properties : sequence of str, optional
        The case's claimed properties by default.
    refinements : int
        While a property is ``inconclusive``, refine both runs again (RK4: halve both steps; adaptive:
        divide both tolerances by :data:`TOLERANCE_RATIO`), at most this many times.
    compiled : bool
        Compiled C (``True``) or CasADi's virtual machine, which the adaptive method cannot use: then,
        as without a C compiler (warned by :func:`~dzsym.simulate.integrate.adaptive_for`), RK4.
    pair : bool
        Run the finer comparison (``False``: one run, no error estimate, every failure ``violated``;
        the targeted search's and the sweep's rows).
    method : {"adaptive", "rk4"}
        The compiled adaptive Dormand-Prince 5(4) with events, the integrals as quadratures and every
        pointwise side watched at each accepted step (:mod:`dzsym.testing.running`; memory
        independent of the horizon), or fixed-step RK4 at ``dt`` and ``dt/2``.
    rtol, atol : float
        The adaptive coarse run's tolerances (:data:`CHECK_RTOL`, :data:`CHECK_ATOL`).
    samples : int
        The adaptive run's kept samples when ``dt`` is not given (:data:`CHECK_SAMPLES`).
    loop : ClosedLoop, optional
        The loop to run when it is not the case's own (a mutant's), checked against the case's claims.
    memory_limit : float or None
        Bytes each run's kept samples may take (:func:`~dzsym.simulate.integrate.simulate`).

    Raises
    ------
    SimulationError
        When the coarse run blows up (the caller reports it as a blow-up).

    Notes
    -----
    **The adaptive error estimate.** The draw is run at ``(rtol, atol)`` and again at both divided by
    ``r =`` :data:`TOLERANCE_RATIO` on the same sample times; the error of a margin is estimated as
    the largest change of its slack over the samples and of each monitored minimum between the two
    runs. Why that bounds the coarse run's error: the local error per step is held below the
    tolerance, so the global error of a stable run grows in proportion to it, ``e(tol) ~ C tol``
    (Hairer, Norsett and Wanner, I, II.4: tolerance proportionality; the events restart the steps at
    each switch, so the switches do not break it as they break RK4's order). Then the difference of
    the two runs is ``e_c - e_f = (1 - 1/r) e_c``, i.e. ``e_c = difference / (1 - 1/r)``, 1.11 times the
    difference for ``r = 10``; :data:`SAFETY_FACTOR` = 4 leaves room for a run whose error is not yet
    proportional (measured on the bundled laws: the coarse margins move by less than the estimate when
    the tolerance is cut again, docs/BENCHMARKS.md). The integrator's own embedded estimate (``b5 - b4``
    per step) is not used alone: it bounds each step's local error, not the margin's global error.
    """
    if method not in CHECK_METHODS:
        raise ModelError(f"method={method!r} must be one of {CHECK_METHODS}")
    horizons = case.horizons
    t_final = horizons.t_final if t_final is None else t_final
    wanted = tuple(case.properties if properties is None else properties)
    loop = case.require_loop("checked") if loop is None else loop
    if method == "adaptive" and compiled and adaptive_for(loop, watch=watch_for(case, wanted, loop=loop)) is not None:
        try:
            return _check_adaptive(case, loop, parameters, initial_state, t_final, dt, wanted, refinements, pair,
                                   rtol, atol, samples, memory_limit)
        except IntegratorStalled:
            pass  # the adaptive run stalled at a chattering surface (a limit of the integrator): the RK4 pair decides
    dt = horizons.dt if dt is None else dt

    def run_at(step, decimation):
        return simulate(loop, t_final=t_final, dt=step, parameters=parameters, initial_state=initial_state,
                        decimation=decimation, compiled=compiled, memory_limit=memory_limit,
                        limits=dict(horizons.limits) if horizons is not None else None)

    coarse = run_at(dt, 1)
    simulations = 1
    measurements = _measurements(case, coarse)
    coarse_profiles = _profiles(case, coarse, wanted, loop)
    if not pair:
        results = {k: _single(p, dt) for k, p in coarse_profiles.items()}
        return DrawCheck(results, (dt,), simulations, measurements, coarse)
    step = dt
    for level in range(refinements + 1):
        try:
            fine = run_at(step / 2, 1)
        except SimulationError as error:
            return DrawCheck(_failed_fine(coarse_profiles, step, error, None), (step,), simulations + 1, measurements,
                             coarse)
        simulations += 1
        fine_profiles = _profiles(case, fine, wanted, loop)
        results = {k: _paired(coarse_profiles[k], fine_profiles[k], step) for k in wanted}
        if level == refinements or not any(r.outcome == INCONCLUSIVE for r in results.values()):
            return DrawCheck(results, (step, step / 2), simulations, measurements, coarse)
        coarse, coarse_profiles, step = fine, fine_profiles, step / 2
    raise AssertionError("unreachable")  # pragma: no cover


def _samples_at(run, indices):
    """``run`` at the samples ``indices`` only (its metadata, the monitor's included, kept)."""
    return replace(run, t=run.t[indices], signals={k: np.asarray(v)[indices] for k, v in run.signals.items()})


def _check_adaptive(case, loop, parameters, initial_state, t_final, dt, wanted, refinements, pair, rtol, atol,
                    samples, memory_limit) -> DrawCheck:
    """:func:`check_draw` on watched adaptive runs (two tolerances)."""
    watch = watch_for(case, wanted, loop=loop)
    if dt is None:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise ModelError(f"samples={samples!r} must be an integer >= 1")
        dt = float(t_final) / samples

    budget = {"max_steps": step_budget(case, t_final)}

    def run_at(r, a, times=None):
        return simulate(loop, t_final=t_final, dt=dt, parameters=parameters, initial_state=initial_state,
                        method="adaptive", rtol=r, atol=a, watch=watch, memory_limit=memory_limit, sample_times=times,
                        limits=dict(case.horizons.limits) if case.horizons is not None else None,
                        adaptive_options=budget)

    coarse = run_at(rtol, atol)
    simulations = 1
    measurements = _measurements(case, coarse)
    coarse_profiles = _profiles(case, coarse, wanted, loop)
    if not pair:
        extremes = monitor_extremes(coarse)
        results = {k: _single(p, dt, extremes) for k, p in coarse_profiles.items()}
        return DrawCheck(results, (dt,), simulations, measurements, coarse, "adaptive", ((rtol, atol),))
    for level in range(refinements + 1):
        fine_rtol, fine_atol = rtol / TOLERANCE_RATIO, atol / TOLERANCE_RATIO
        extremes = monitor_extremes(coarse)
        grid = coarse.t[1:]
        worst = np.array(sorted({when for _, when, *_ in extremes.values() if math.isfinite(when)}), dtype=float)
        times = np.union1d(grid, worst)
        try:
            both = run_at(fine_rtol, fine_atol, times)
        except SimulationError as error:
            return DrawCheck(_failed_fine(coarse_profiles, dt, error, extremes), (dt,), simulations + 1, measurements,
                             coarse, "adaptive", ((rtol, atol),))
        simulations += 1
        fine = _samples_at(both, np.concatenate([[0], 1 + np.searchsorted(times, grid)]))
        probe = _samples_at(both, np.concatenate([[0], 1 + np.searchsorted(times, worst)]))
        fine_profiles = _profiles(case, fine, wanted, loop)
        probe_profiles = _profiles(case, probe, wanted, loop)
        results = {k: _paired(coarse_profiles[k], fine_profiles[k], dt, extremes, probe_profiles[k]) for k in wanted}
        if level == refinements or not any(r.outcome == INCONCLUSIVE for r in results.values()) \
                or fine_rtol / TOLERANCE_RATIO < 1e-14:
            return DrawCheck(results, (dt,), simulations, measurements, coarse, "adaptive",
                             ((rtol, atol), (fine_rtol, fine_atol)))
        coarse, coarse_profiles, rtol, atol = fine, fine_profiles, fine_rtol, fine_atol
    raise AssertionError("unreachable")  # pragma: no cover


def _measurements(case, run) -> dict:
    if not any(k.startswith("x_tilde_") for k in run.names) or not {"epsilon", "lambda"} <= set(run.parameters):
        return {}
    return {"omega_eps_entry": omega_eps_entry(run)}


def omega_eps_entry(run, *, factor: float = 2.0) -> Measurement:
    """The time after which ``x_tilde`` stays inside ``Omega_eps`` enlarged ``factor`` times (a figure).

    ``Omega_eps = { |x_tilde_i| <= 2^i lambda^(i-n+1) eps }`` (THEORY.md). The claims give no rate of
    convergence, so this is reported, never checked; ``inf`` when the run ends outside.
    """
    lam, eps = float(run.parameters["lambda"]), float(run.parameters["epsilon"])
    names = sorted((k for k in run.names if k.startswith("x_tilde_")), key=lambda k: int(k.rsplit("_", 1)[1]))
    bounds = [float(b) for b in omega_eps_bounds(len(names), lam, eps)]
    outside = np.zeros(run.t.shape, dtype=bool)
    for name, half_width in zip(names, bounds):
        values = np.asarray(run[name], dtype=float)
        outside |= ~(np.abs(values) <= factor * half_width)
    if outside[-1]:
        value = math.inf
    elif not outside.any():
        value = float(run.t[0])
    else:
        value = float(run.t[int(np.flatnonzero(outside)[-1]) + 1])
    return Measurement("omega_eps_entry", value,
                       f"time after which x_tilde stays inside {factor:g} x Omega_eps (half-widths "
                       f"{[f'{b:.3g}' for b in bounds]}) until t = {run.t[-1]:g} s; measured, not claimed")
