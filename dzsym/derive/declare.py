"""A law in one call: :func:`declare` writes the :class:`~dzsym.derive.case.Case` a law file used to spell out.

A user states the plant (with its true values for simulation and the bounds of its unknowns), the
dead-zone bounds, the law (command, estimates with their update laws and gains), the claims and the
design values, each once. Everything else is derived, and any of it can be given instead:

- ``V``, the standard adaptive candidate of paper 001 eq. (19) from the estimates and their gains
  (class A: one estimate per coefficient ``a_i``, then one of ``1/(b m)``);
- the pointwise derivation and the closed loop, both from the one law (the class A and B builders);
- ``rebuild``, the same construction applied to another law, so that ``dzsym mutate`` edits it once;
- the claimed properties and their :class:`~dzsym.derive.case.Dissipation`, read off the first
  claim expected proved (``-rate signal^2`` terms, a ``gain^2 signal^2`` supply term);
- the hypothesis values (the known bounds ``m_min``, ``m_max``, ``rho`` when a hypothesis uses them,
  and the ``claim_values``), the design-condition checks (the plant's linear part, each robust-gain
  hypothesis ``k >= rho/m_min``), a state box around the initial state, and horizons.

The :class:`Declaration` a case carries records which fields were given and which derived, and where
the declaration was written; ``dzsym list FILE`` prints it.

Notes
-----
The law's symbols are the builders' own: the signals of :func:`signals_of` (class A ``s``,
``u_fd``, ``Y_i``, ``d``), the unknown slope ``m`` and the known bounds ``m_min``, ``m_max`` and
``rho`` (positive symbols of those names), the filter pole (the design value named ``lambda``
unless ``filter_pole`` says otherwise) and the boundary layer (``epsilon``, or ``boundary_layer``).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import sympy as sp

from dzsym.derive.case import Case, Dissipation
from dzsym.derive.class_a import (
    adaptive_lyapunov,
    class_a_closed_loop,
    class_a_dynamics,
    class_a_signals,
    initial_estimate_presets,
)
from dzsym.derive.closed_loop import AdaptiveLaw
from dzsym.derive.derivation import PROVED, Claim, Derivation
from dzsym.errors import DerivationError
from dzsym.model.conditions import check_plant_linear_part, check_robust_gain
from dzsym.model.deadzone import DeadZone, DeadZoneBounds
from dzsym.model.examples import Example, Horizons
from dzsym.model.filtered_error import tuning_error
from dzsym.model.plants import PlantA, PlantB

__all__ = ["DEFAULT_HORIZONS", "KNOWN_BOUNDS", "SLOPE", "Declaration", "Estimate", "declare", "describe", "signals_of"]

#: The derivation's unknown dead-zone slope and the known bounds of it and of ``|d(v)|`` (paper 001 A4, eq. 5).
SLOPE = sp.Symbol("m", positive=True)
KNOWN_BOUNDS = sp.symbols("m_min m_max rho", positive=True)
#: Horizons of a law that states none: an RK4 step of 0.1 ms (transients up to about 1e3 1/s), 5 s runs
#: (several periods of a reference of unit frequency), 1 s per property draw.
DEFAULT_HORIZONS = Horizons(dt=1e-4, t_final=5.0, check=1.0)
#: How the derived claim text writes a signal whose loop name is not how the papers write it.
_SPOKEN = {"d_over_m": "(d/m)"}
_PROPERTIES = ("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate")


@dataclass(frozen=True)
class Estimate:
    """One adaptive estimate: its update law, its adaptation gain and where it starts.

    Parameters
    ----------
    rate : Expr
        The update law, in signal symbols (projection written as ``Piecewise``).
    gain : Symbol, optional
        The adaptation gain (``gamma`` in ``(thetahat - theta)^2/(2 gamma)``): the standard
        candidate ``V`` needs it; a law that gives ``lyapunov`` may leave it out.
    start : float
        The initial estimate of the simulations.
    within : (Symbol, Symbol), optional
        The projection set ``(lower, upper)`` the estimate must never leave (class B).
    """

    rate: object
    gain: object = None
    start: float = 0.0
    within: tuple | None = None


@dataclass(frozen=True)
class Declaration:
    """What :func:`declare` was given and what it derived, for ``dzsym list`` and the error messages.

    ``given`` names the fields the user wrote; ``derived`` maps each other field to a sentence saying
    what it was derived from; ``where`` is the file and line of the ``declare(...)`` call.
    """

    given: tuple
    derived: dict
    where: str = ""
    filter_pole: object = None
    boundary_layer: object = None


def signals_of(plant) -> object:
    """The pointwise signal symbols of ``plant``'s class (class A: ``s``, ``u_fd``, ``Y_i``, ``d``)."""
    if isinstance(plant, PlantA):
        return class_a_signals(len(plant.coefficients))
    raise DerivationError(f"plant={plant!r}: a declared law needs a dzsym.PlantA or dzsym.PlantB")


def _caller() -> str:
    """``file:line`` of the code that called :func:`declare` (the user's declaration)."""
    frame = sys._getframe(2)
    path = Path(frame.f_code.co_filename)
    try:  # as the user would name it, from the working directory
        path = path.resolve().relative_to(Path.cwd().resolve())
    except (ValueError, OSError):
        pass
    return f"{path}:{frame.f_lineno}"


class _Fields:
    """The declaration's arguments, with the refusals that say which line to add."""

    def __init__(self, name, where, values):
        self.name, self.where, self.values = name, where, values

    def refuse(self, message: str):
        raise DerivationError(f"law {self.name!r}: {message}")

    def need(self, field_name: str, line: str):
        value = self.values.get(field_name)
        if value is None:
            self.refuse(f"declare(...) has no {field_name}; add the line  {line}")
        return value


def declare(
    name=None,
    *,
    title=None,
    source=None,
    plant=None,
    true_values=None,
    dead_zone=None,
    bounds=None,
    reference=None,
    initial_state=None,
    example=None,
    command=None,
    estimates=None,
    design_values=None,
    claims=None,
    hypotheses=(),
    claim_values=None,
    filter_pole=None,
    boundary_layer=None,
    lyapunov=None,
    outputs=None,
    findings=(),
    state_box=None,
    tied_states=None,
    horizons=None,
    properties=None,
    dissipation=None,
    property_values=None,
    hypothesis_values=None,
    design_conditions=None,
    design_ranges=None,
    presets=None,
    preset=None,
    studies=None,
    state_spreads=None,
    estimate_box=None,
    benchmark=None,
) -> Case:
    """Declare a law once and get the :class:`~dzsym.derive.case.Case` every stage takes.

    Parameters
    ----------
    name, title, source : str
        Stated once: the case's, the law's, the derivation's and the example's.
    plant : PlantA
        The plant; with ``true_values`` (``{unknown: number}``, for simulation only), ``dead_zone``
        (the true :class:`~dzsym.model.deadzone.DeadZone`), ``bounds`` (the known
        :class:`~dzsym.model.deadzone.DeadZoneBounds`), ``reference`` (``x_d(t)``) and
        ``initial_state``. ``example`` (an :class:`~dzsym.model.examples.Example`) gives all of them
        at once, with its state box, horizons and initial-estimate cases.
    command : Expr
        The dead-zone command ``v`` in signal symbols (:func:`signals_of`).
    estimates : dict
        ``{estimate symbol: Estimate(rate, gain=..., start=...)}``; class A: one per coefficient of
        the plant, in order, then the estimate of ``1/(b m)``.
    design_values : dict
        ``{design symbol: number}``, stated once: the loop's defaults and the design checks' inputs
        (their order is the law's ``design``).
    claims : tuple of Claim
        ``V' <= W`` claims; the first expected proved is the rate inequality the properties test.
    hypotheses : tuple of Assumption
        What the claims may assume (in the unknown slope ``m`` and the known bounds ``m_min``,
        ``m_max``, ``rho``, the signal ``d`` ...).
    claim_values : dict, optional
        ``{symbol: number}`` for symbols only the claims use (``gamma_inf``, ``h``): declared design
        symbols of the derivation, values for the design checks and the property checks.
    filter_pole, boundary_layer : Symbol, optional
        The filter pole ``lambda`` and the boundary layer ``epsilon`` (default: the design values of
        those names; a law without a boundary layer has none).
    lyapunov : Expr or callable, optional
        ``V`` when it is not the standard candidate: an expression in the derivation's symbols (the
        slope ``m``), or ``lyapunov(slope)``.
    outputs : dict, optional
        Further named loop outputs in signal symbols (``{"v_h": v_h}``).
    findings : tuple of Derivation, optional
        Further derivations (findings, expected refutations) beside the one derived.
    state_box, tied_states, horizons, properties, dissipation, property_values, hypothesis_values, \
design_conditions, design_ranges, presets, preset, studies, state_spreads, estimate_box, benchmark
        The :class:`~dzsym.derive.case.Case` fields, each derived when left out (see the module
        notes). ``studies`` may be a callable ``studies(derivation) -> tuple of Study``, called with
        the derived derivation.

    Returns
    -------
    Case
        With ``law``, ``rebuild`` and ``declaration`` set.

    Raises
    ------
    DerivationError
        One line naming the missing or wrong field and the line to add.

    Examples
    --------
    ``docs/examples/first_order.py`` declares the tour's law in about thirty lines.
    """
    arguments = dict(locals())
    where = _caller()
    given = {key: value for key, value in arguments.items() if key != "name" and value is not None
             and not (isinstance(value, tuple) and not value)}
    if not isinstance(name, str) or not name.strip():
        raise DerivationError(f"declare(...) needs the law's name first: declare(\"my_law\", title=..., ...) "
                              f"(got name={name!r})")
    fields = _Fields(name, where, given)
    fields.need("title", 'title="what the law is",')
    fields.need("source", 'source="where it comes from (a paper, your notes)",')
    derived = {}
    example = _example(fields, name, source, example, derived)
    built = _Built(fields, example, derived)
    return built.case()


def _example(fields: _Fields, name, source, example, derived) -> Example:
    values = fields.values
    if example is not None:
        if not isinstance(example, Example):
            fields.refuse(f"example={example!r} is not a dzsym.Example")
        clash = sorted(k for k in ("plant", "true_values", "dead_zone", "bounds", "reference", "initial_state")
                       if k in values)
        if clash:
            fields.refuse(f"example=... already gives {', '.join(clash)}: give either the example or the fields")
        return example
    plant = fields.need("plant", "plant=dzsym.PlantA(\"my_plant\", states=(x,), coefficients=(a,), "
                                 "regressors=(-sp.sin(x),), gain=b, time=t),")
    if not isinstance(plant, PlantA | PlantB):
        fields.refuse(f"plant={plant!r} is neither a dzsym.PlantA nor a dzsym.PlantB")
    symbols = (*plant.coefficients, plant.gain) if isinstance(plant, PlantA) else tuple(plant.parameters)
    true_values = fields.need("true_values", "true_values={" + ", ".join(f"{s}: 1.0" for s in symbols) + "},")
    missing = [str(s) for s in symbols if s not in true_values]
    if missing:
        fields.refuse(f"true_values has no value for {', '.join(missing)}; add them: true_values={{..., "
                      + ", ".join(f"{s}: 1.0" for s in missing) + "}")
    dead = fields.need("dead_zone", "dead_zone=dzsym.DeadZone(b_r=0.4, b_l=-0.3, m_r=1.0),")
    if not isinstance(dead, DeadZone):
        fields.refuse(f"dead_zone={dead!r} is not a dzsym.DeadZone")
    bounds = fields.need("bounds", "bounds=dzsym.DeadZoneBounds(b_r=(0.1, 0.5), b_l=(-0.5, -0.1), m=(0.8, 1.2)),")
    if not isinstance(bounds, DeadZoneBounds):
        fields.refuse(f"bounds={bounds!r} is not a dzsym.DeadZoneBounds")
    reference = fields.need("reference", f"reference=sp.sin({plant.time}),")
    start = fields.need("initial_state", f"initial_state={tuple(0.0 for _ in plant.states)},")
    if len(tuple(start)) != len(plant.states):
        fields.refuse(f"initial_state={tuple(start)!r} has {len(tuple(start))} entries for the plant's "
                      f"{len(plant.states)} states {tuple(map(str, plant.states))}")
    return Example(name=name, source=source, plant=plant, true_values=dict(true_values), dead_zone=dead,
                   bounds=bounds, reference=sp.sympify(reference), initial_state=tuple(start))


class _Built:
    """The derivation, the loop and the case of one declaration (class A)."""

    def __init__(self, fields: _Fields, example: Example, derived: dict):
        self.fields, self.example, self.derived = fields, example, derived
        values = fields.values
        self.plant = example.plant
        if not isinstance(self.plant, PlantA):
            fields.refuse("declare(...) builds class-A laws (dzsym.PlantA); write a class-B law's Case with "
                          "dzsym.class_b_closed_loop (derivations/jasim_t1.py)")
        self.signals = signals_of(self.plant)
        self.design_values = dict(fields.need("design_values", "design_values={k_d: 4.0, lam: 1.0},"))
        self.claim_values = dict(values.get("claim_values") or {})
        self.command = fields.need("command", "command=-k_d * s + ...,")
        self.estimates = self._estimates(fields.need(
            "estimates", "estimates={thetahat: dzsym.Estimate(-gamma * Y * s, gain=gamma), ...},"))
        self.claims = tuple(fields.need("claims", "claims=(dzsym.Claim(\"C1\", -k_d * s**2, \"V' <= -k_d s^2\"),),"))
        if not self.claims or not all(isinstance(c, Claim) for c in self.claims):
            fields.refuse(f"claims={values['claims']!r} must be a non-empty tuple of dzsym.Claim")
        self.hypotheses = tuple(values.get("hypotheses", ()))
        self.pole = self._named("filter_pole", "lambda", required=True)
        self.layer = self._named("boundary_layer", "epsilon", required=False)
        self.outputs = dict(values.get("outputs") or {})
        self.law = AdaptiveLaw(
            name=fields.name, title=values["title"], source=values["source"], plant_class="A",
            command=sp.sympify(self.command), estimates={e: sp.sympify(est.rate) for e, est in self.estimates.items()},
            design=tuple(self.design_values),
        )
        self.lyapunov = self._lyapunov(values.get("lyapunov"))

    # -- the pieces ------------------------------------------------------------------------
    def _estimates(self, estimates) -> dict:
        if not isinstance(estimates, dict) or not estimates:
            self.fields.refuse(f"estimates={estimates!r} must be a dict {{estimate: dzsym.Estimate(rate, gain=...)}}")
        for symbol, estimate in estimates.items():
            if not isinstance(symbol, sp.Symbol):
                self.fields.refuse(f"estimates key {symbol!r} is not a sympy Symbol")
            if not isinstance(estimate, Estimate):
                self.fields.refuse(f"estimates[{symbol}]={estimate!r} is not a dzsym.Estimate; write "
                                   f"{symbol}: dzsym.Estimate({estimate}, gain=..., start=0.0)")
        return dict(estimates)

    def _named(self, field_name: str, symbol_name: str, *, required: bool):
        given = self.fields.values.get(field_name)
        if given is not None:
            if given not in self.design_values:
                self.fields.refuse(f"{field_name}={given} is not one of design_values; add it there: "
                                   f"design_values={{..., {given}: 1.0}}")
            return given
        found = next((s for s in self.design_values if str(s) == symbol_name), None)
        if found is None and required:
            self.fields.refuse(f"no filter pole: add a design value named {symbol_name} (lam = "
                               f"sp.Symbol(\"{symbol_name}\", positive=True); design_values={{..., lam: 1.0}}) "
                               f"or the line  {field_name}=lam,")
        if found is not None:
            self.derived[field_name] = f"the design value named {symbol_name}"
        return found

    def _lyapunov(self, given):
        if callable(given):
            return given
        if given is not None:
            expr = sp.sympify(given)
            return lambda slope: expr.xreplace({SLOPE: slope})
        coefficients = len(self.plant.coefficients)
        estimates = list(self.estimates)
        line = "lyapunov=s**2/(2*b*m) + ...,"
        if len(estimates) != coefficients + 1:
            self.fields.refuse(f"the standard V needs {coefficients + 1} estimates (one per coefficient "
                               f"{', '.join(map(str, self.plant.coefficients))}, then one of 1/(b m)); estimates "
                               f"has {len(estimates)}: give V yourself with the line  {line}")
        gains = [self.estimates[e].gain for e in estimates]
        missing = [str(e) for e, g in zip(estimates, gains) if g is None]
        if missing:
            self.fields.refuse(f"the standard V needs the gain of {', '.join(missing)}: write "
                               f"{missing[0]}: dzsym.Estimate(rate, gain=gamma, ...), or give  {line}")
        error = tuning_error(self.signals.s, self.layer) if self.layer is not None else self.signals.s
        theta_hat, phi_hat = estimates[:-1], estimates[-1]
        theta_gains, eta = set(gains[:-1]), gains[-1]
        self.derived["lyapunov"] = ("the standard adaptive candidate " + ("s_eps" if self.layer is not None else "s")
                                    + "^2/(2 b m) + sum (thetahat_i - a_i/(b m))^2/(2 gain_i) + "
                                    "(phihat - 1/(b m))^2/(2 gain), from the estimates and their gains")
        if len(theta_gains) == 1:
            gamma = gains[0]
            return lambda slope: adaptive_lyapunov(self.plant, error, theta_hat, phi_hat, gamma, eta, slope)
        b = self.plant.gain

        def candidate(slope):
            theta = [a / (b * slope) for a in self.plant.coefficients]
            return (error**2 / (2 * b * slope) + sum((th - tr) ** 2 / (2 * g) for th, tr, g in zip(theta_hat, theta, gains))
                    + (phi_hat - 1 / (b * slope)) ** 2 / (2 * eta))
        return candidate

    def derivation(self, law: AdaptiveLaw) -> Derivation:
        """The pointwise derivation of the claims, built from ``law``."""
        signals, plant = self.signals, self.plant
        dynamics = class_a_dynamics(law, plant, signals, SLOPE)
        V = self.lyapunov(SLOPE)
        parts = [*dynamics.values(), V]
        parts += [h.relation for h in self.hypotheses]
        for claim in self.claims:
            parts += [claim.bound, *(h.relation for h in claim.extra), *([claim.lhs] if claim.lhs is not None else [])]
        used = set().union(*(sp.sympify(p).free_symbols for p in parts))
        design = [s for s in law.design if s in used]
        design += [s for s in KNOWN_BOUNDS if s in used]
        design += [s for s in self.claim_values if s in used and s not in design]
        return Derivation(
            name=self.fields.name, title=law.title, source=law.source, dynamics=dynamics, lyapunov=V,
            signals=signals.all, unknowns=(*plant.coefficients, plant.gain, SLOPE), design=tuple(design),
            hypotheses=self.hypotheses, claims=self.claims,
        )

    def loop(self, law: AdaptiveLaw):
        """The closed loop of ``law`` on the example's plant, with the design values as defaults."""
        return class_a_closed_loop(
            law, self.example, self.signals, lam=self.pole, eps=self.layer, lyapunov_terms=self.lyapunov,
            slope=SLOPE, design_values=self.design_values,
            initial_estimates={e: est.start for e, est in self.estimates.items()},
            extra_outputs=self.outputs or None,
        )

    # -- what is derived from the pieces ------------------------------------------------------
    def _signals(self) -> dict:
        """``{loop output name: its value in signal symbols}``: what a claim's terms may be read as."""
        named = {"s": self.signals.s, "d_over_m": self.signals.d / SLOPE}
        if self.layer is not None:
            named["s_eps"] = tuning_error(self.signals.s, self.layer)
        named.update(self.outputs)
        return named

    def _dissipation(self) -> Dissipation | None:
        claim = next((c for c in self.claims if c.expect == PROVED and not c.without and not c.extra), None)
        if claim is None:
            return None
        known = set(self.design_values) | set(self.claim_values)
        rates, supply = [], None
        for term in sp.Add.make_args(sp.sympify(claim.bound)):
            match = None
            for label, signal in self._signals().items():
                ratio = term / sp.sympify(signal) ** 2  # sympy cancels a signal's square by itself
                if -ratio in known:
                    match = ("rate", str(-ratio), label)
                    break
                root = sp.sqrt(ratio)
                if root in known:
                    match = ("supply", str(root), label)
                    break
            if match is None:
                return None
            kind, gain, label = match
            if kind == "rate":
                rates.append((gain, label))
            elif supply is None:
                supply = (gain, label)
            else:
                return None
        if not rates:
            return None
        text = " - ".join(f"{g} {_SPOKEN.get(s, s)}^2" for g, s in rates)
        if supply:
            text += f" + {supply[0]}^2 {_SPOKEN.get(supply[1], supply[1])}^2"
        return Dissipation(rates=tuple(rates), supply=supply, claim=f"{claim.id}: V' <= -{text}")

    def _state_box(self) -> dict:
        """A box around the initial state: each state within the next whole number beyond ``|x(0)|``."""
        return {str(x): (-float(math.floor(abs(v)) + 1), float(math.floor(abs(v)) + 1))
                for x, v in zip(self.plant.states, self.example.initial_state)}

    def _design_conditions(self):
        m_min, _, rho = KNOWN_BOUNDS
        gains = [h.relation.lhs for h in self.hypotheses
                 if isinstance(h.relation, sp.GreaterThan) and h.relation.lhs in self.design_values
                 and sp.simplify(h.relation.rhs - rho / m_min) == 0]
        values, example = self.design_values, self.example
        return lambda: [*(check_robust_gain(values[k], example.bounds) for k in gains), check_plant_linear_part(example)]

    def _pick(self, field_name: str, derive, because: str):
        value = self.fields.values.get(field_name)
        if value is not None:
            return value
        self.derived[field_name] = because
        return derive()

    def case(self) -> Case:
        values, example = self.fields.values, self.example
        derivation = self.derivation(self.law)
        loop = self.loop(self.law)
        dissipation = self._pick("dissipation", self._dissipation, "read off the first claim expected proved")
        properties = self._pick(
            "properties",
            lambda: () if dissipation is None else tuple(p for p in _PROPERTIES if not (dissipation.supply and p == "lyapunov")),
            "every property the rate inequality gives" if dissipation is not None
            else "none: no claim reads as V' <= -sum rate signal^2 (declare dissipation=... to test properties)")
        parameters = {str(p) for p in loop.parameters}
        claim_numbers = {str(k): v for k, v in self.claim_values.items()}
        property_values = self._pick(
            "property_values",
            lambda: {n: claim_numbers[n] for n in (dissipation.names[0] if dissipation else ())
                     if n not in parameters and n in claim_numbers},
            "the claim values the rate inequality names")
        uses_bounds = any(s in sp.sympify(h.relation).free_symbols for h in self.hypotheses for s in KNOWN_BOUNDS)
        hypothesis_values = self._pick(
            "hypothesis_values",
            lambda: {**(example.bounds.named_values() if uses_bounds else {}), **claim_numbers},
            "the known bounds m_min, m_max, rho (where a hypothesis uses them) and the claim values")
        state_box = self._pick("state_box", lambda: dict(example.state_box) or self._state_box(),
                               "the example's" if example.state_box else
                               "each plant state within the next whole number beyond |x(0)|")
        horizons = self._pick("horizons", lambda: example.horizons or DEFAULT_HORIZONS,
                              "the example's" if example.horizons else "the defaults (dzsym.derive.declare.DEFAULT_HORIZONS)")
        presets = self._pick("presets", lambda: initial_estimate_presets(self.law, example),
                             "every estimate at each of the example's initial estimates")
        design_conditions = self._pick("design_conditions", self._design_conditions,
                                       "the plant's linear part and each robust-gain hypothesis k >= rho/m_min")
        studies = values.get("studies", ())
        studies = tuple(studies(derivation) if callable(studies) else studies)
        options = {key: values[key] for key in ("tied_states", "design_ranges", "preset", "state_spreads",
                                                "estimate_box", "benchmark") if key in values}
        if "tied_states" not in options and example.tied_states:
            options["tied_states"] = dict(example.tied_states)
        declaration = Declaration(given=tuple(values),
                                  derived=dict(self.derived), where=self.fields.where,
                                  filter_pole=self.pole, boundary_layer=self.layer)
        builder = self

        def rebuild(law: AdaptiveLaw) -> Case:
            """The case built again from ``law`` (a mutant): one edit reaches the proof and the loop."""
            return replace(case, derivations=(builder.derivation(law),), loop=builder.loop(law), law=law, studies=())

        case = Case(
            name=self.fields.name, title=values["title"], source=values["source"],
            derivations=(derivation, *values.get("findings", ())), loop=loop, bounds=example.bounds,
            state_box=state_box, properties=tuple(properties), property_values=dict(property_values),
            dissipation=dissipation, horizons=horizons, presets=dict(presets), studies=studies,
            design_conditions=design_conditions, hypothesis_values=dict(hypothesis_values),
            law=self.law, rebuild=rebuild, declaration=declaration, **options,
        )
        return case


#: The fields ``dzsym list`` shows for a declared case, in order, with how each is read off the case.
_SHOWN = (
    ("lyapunov", lambda case: str(case.realized[0].lyapunov) if case.realized else "(no derivation)"),
    ("filter_pole", lambda case: str(case.declaration.filter_pole)),
    ("boundary_layer", lambda case: str(case.declaration.boundary_layer)),
    ("state_box", lambda case: ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in case.state_box.items())),
    ("horizons", lambda case: (f"dt={case.horizons.dt:g} s, t_final={case.horizons.t_final:g} s, "
                               f"check={case.horizons.check:g} s") if case.horizons else "none"),
    ("properties", lambda case: ", ".join(case.properties) or "none"),
    ("dissipation", lambda case: case.dissipation.claim if case.dissipation else "none"),
    ("property_values", lambda case: ", ".join(f"{k}={v}" for k, v in case.property_values.items()) or "none"),
    ("hypothesis_values", lambda case: ", ".join(f"{k}={v:g}" for k, v in case.hypothesis_values.items()) or "none"),
    ("presets", lambda case: ", ".join(case.presets) or "none"),
    ("design_conditions", lambda case: "declared" if case.design_conditions else "none"),
)


def describe(case) -> list:
    """``[(field, value, "given" or "derived: why")]`` for a case made by :func:`declare` (else ``[]``)."""
    declaration = case.declaration
    if not isinstance(declaration, Declaration):
        return []
    rows = []
    for name, read in _SHOWN:
        if name in declaration.derived:
            note = f"derived: {declaration.derived[name]}"
        elif name in declaration.given:
            note = "given"
        else:
            continue
        rows.append((name, read(case), note))
    return rows
