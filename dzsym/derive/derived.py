"""What a declaration derives: the derivation, the loop, ``V``, the properties and the rest of a case.

:class:`Builder` turns the fields of :func:`dzsym.derive.declare.declare` into the
:class:`~dzsym.derive.case.Case` the long form spelled out: the pointwise derivation and the closed
loop from the one law (the class A and class B builders), the standard adaptive candidate ``V``
(paper 001 eq. 19; paper 000's for class B), the rate inequality read off the first claim expected
proved, the hypothesis values, the design checks, a state box and horizons, each only where the
declaration does not give it, and the ``rebuild`` that applies the same construction to an edited law.
"""

from __future__ import annotations

import math
from dataclasses import replace

import sympy as sp

from dzsym.derive.case import Case, Dissipation
from dzsym.derive.class_a import (
    adaptive_lyapunov,
    class_a_closed_loop,
    class_a_dynamics,
    initial_estimate_presets,
)
from dzsym.derive.class_b import class_b_closed_loop, filtered_error_rate, observer_error_rates
from dzsym.derive.closed_loop import AdaptiveLaw
from dzsym.derive.declaration import (
    DEFAULT_HORIZONS,
    KNOWN_BOUNDS,
    SLOPE,
    Declaration,
    Estimate,
    Fields,
    Variant,
    class_b_unknowns,
    signals_of,
)
from dzsym.derive.derivation import PROVED, Claim, Derivation
from dzsym.model.conditions import check_plant_linear_part, check_robust_gain
from dzsym.model.examples import Example
from dzsym.model.filtered_error import tuning_error
from dzsym.model.plants import PlantB

__all__ = ["Builder"]

#: How the derived claim text writes a signal whose loop name is not how the papers write it.
_SPOKEN = {"d_over_m": "(d/m)"}
_PROPERTIES = ("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate")
class Builder:
    """The derivation, the loop and the case of one declaration (class A or class B)."""

    def __init__(self, fields: Fields, example: Example, derived: dict):
        self.fields, self.example, self.derived = fields, example, derived
        values = fields.values
        self.plant = example.plant
        self.class_b = isinstance(self.plant, PlantB)
        self.signals = signals_of(self.plant)
        self.design_values = dict(fields.need("design_values", "design_values={k_d: 4.0, lam: 1.0},"))
        self.claim_values = dict(values.get("claim_values") or {})
        self.set_values = dict(values.get("set_values") or {})
        self.unknown_values = dict(values.get("unknown_values") or {})
        fields.need("command", "command=-k_d * s + ...,")
        fields.need("estimates", "estimates={thetahat: dzsym.Estimate(-gamma * Y * s, gain=gamma), ...},")
        if self.class_b:
            fields.need("observer", "observer={Zhat_1: dzsym.Estimate(rate, gain=P_1, start=0.0), ...},")
        self.claims = tuple(fields.need("claims", "claims=(dzsym.Claim(\"C1\", -k_d * s**2, \"V' <= -k_d s^2\"),),"))
        if not self.claims or not all(isinstance(c, Claim) for c in self.claims):
            fields.refuse(f"claims={values['claims']!r} must be a non-empty tuple of dzsym.Claim")
        self.pole = self._named("filter_pole", "lambda", required=True)
        self.layer = self._named("boundary_layer", "epsilon", required=self.class_b)
        self.outputs = dict(values.get("outputs") or {})
        self.estimates, self.observer, self.hypotheses = self._pieces(self.signals)
        self.law = self.law_at(self.signals)
        if self.class_b:
            self.unknowns = class_b_unknowns(self.plant)
            self.lyapunov = self._class_b_lyapunov(values.get("lyapunov"))
        else:
            self.lyapunov = self._lyapunov(values.get("lyapunov"))

    # -- the pieces ------------------------------------------------------------------------
    def _piece(self, field_name: str, signals):
        """A piece of the law, called with ``signals`` when it is given as a function of them."""
        value = self.fields.values.get(field_name)
        return value(signals) if callable(value) else value

    def _pieces(self, signals) -> tuple:
        estimates = self._estimates("estimates", self._piece("estimates", signals))
        observer = self._estimates("observer", self._piece("observer", signals) or {}) if self.class_b else {}
        if not self.class_b and any(e.within is not None for e in estimates.values()):
            self.fields.refuse("estimates: a class-A loop does not project its estimates (within=...); "
                               "write the projection into the rate as a Piecewise")
        hypotheses = self._piece("hypotheses", signals)
        return estimates, observer, tuple(hypotheses or ())

    def law_at(self, signals) -> AdaptiveLaw:
        """The law with its pieces read at ``signals`` (a finding's other structure, or the plant's own)."""
        values = self.fields.values
        estimates, observer, _ = self._pieces(signals) if signals is not self.signals else \
            (self.estimates, self.observer, None)
        return AdaptiveLaw(
            name=self.fields.name, title=values["title"], source=values["source"],
            plant_class="B" if self.class_b else "A", command=sp.sympify(self._piece("command", signals)),
            estimates={e: sp.sympify(est.rate) for e, est in estimates.items()},
            design=tuple(self.design_values),
            estimate_sets={e: tuple(est.within) for e, est in estimates.items() if est.within is not None},
            observer={z: sp.sympify(est.rate) for z, est in observer.items()},
        )

    def _estimates(self, field_name: str, estimates) -> dict:
        if not isinstance(estimates, dict) or not estimates:
            self.fields.refuse(f"{field_name}={estimates!r} must be a dict {{estimate: dzsym.Estimate(rate, gain=...)}}")
        for symbol, estimate in estimates.items():
            if not isinstance(symbol, sp.Symbol):
                self.fields.refuse(f"{field_name} key {symbol!r} is not a sympy Symbol")
            if not isinstance(estimate, Estimate):
                self.fields.refuse(f"{field_name}[{symbol}]={estimate!r} is not a dzsym.Estimate; write "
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
            what = "filter pole" if field_name == "filter_pole" else "boundary layer (a class-B law's s_eps needs one)"
            self.fields.refuse(f"no {what}: add a design value named {symbol_name} (sp.Symbol(\"{symbol_name}\", "
                               f"positive=True) in design_values) or the line  {field_name}=...,")
        if found is not None:
            self.derived[field_name] = f"the design value named {symbol_name}"
        return found

    def _gains(self, estimates, line: str) -> list:
        missing = [str(e) for e in estimates if self.estimates[e].gain is None]
        if missing:
            self.fields.refuse(f"the standard V needs the gain of {', '.join(missing)}: write "
                               f"{missing[0]}: dzsym.Estimate(rate, gain=gamma, ...), or give  {line}")
        return [self.estimates[e].gain for e in estimates]

    def _lyapunov(self, given):
        """Class A: ``V(slope)``, the standard candidate of paper 001 eq. (19) unless given."""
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
        gains = self._gains(estimates, line)
        error = tuning_error(self.signals.s, self.layer) if self.layer is not None else self.signals.s
        theta_hat, phi_hat = estimates[:-1], estimates[-1]
        eta = gains[-1]
        self.derived["lyapunov"] = ("the standard adaptive candidate " + ("s_eps" if self.layer is not None else "s")
                                    + "^2/(2 b m) + sum (thetahat_i - a_i/(b m))^2/(2 gain_i) + "
                                    "(phihat - 1/(b m))^2/(2 gain) (paper 001 eq. 19), from the estimates and their gains")
        if len(set(gains[:-1])) == 1:
            gamma = gains[0]
            return lambda slope: adaptive_lyapunov(self.plant, error, theta_hat, phi_hat, gamma, eta, slope)
        b = self.plant.gain

        def candidate(slope):
            theta = [a / (b * slope) for a in self.plant.coefficients]
            return (error**2 / (2 * b * slope) + sum((th - tr) ** 2 / (2 * g) for th, tr, g in zip(theta_hat, theta, gains))
                    + (phi_hat - 1 / (b * slope)) ** 2 / (2 * eta))
        return candidate

    def _class_b_lyapunov(self, given):
        """Class B: ``V(Phi, Psi, Z_tilde, {unknown: value})``, paper 000's candidate unless given.

        ``s_eps^2 Phi/(2 w) + (Phi - Phihat)^2/(2 eta) + sum (|Psi_i| - Psihat_i)^2/(2 Gamma_i)
        + sum_j |Psi_k(j)| P_j Ztilde_j^2/2 + sum (u - uhat)^2/(2 gain)`` for the further estimates
        of unknowns ``u`` (``beta``).
        """
        if given is not None:
            if not callable(given):
                self.fields.refuse("lyapunov= for a class-B law is a function V(Phi, Psi, Z_tilde, unknowns) "
                                   "of the values it is read at (the derivation's symbols, or the loop's)")
            return given
        q = len(self.plant.parameters)
        estimates = list(self.estimates)
        line = "lyapunov=lambda Phi, Psi, Z_tilde, unknowns: ...,"
        if len(estimates) < q + 1:
            self.fields.refuse(f"the standard V needs {q + 1} estimates (one of Phi = 1/m, then one of each |Psi_i|); "
                               f"estimates has {len(estimates)}: give V yourself with the line  {line}")
        gains = self._gains(estimates, line)
        further = estimates[q + 1:]
        missing = [str(e) for e in further if self.estimates[e].of is None]
        if missing:
            self.fields.refuse(f"the standard V cannot tell what {', '.join(missing)} estimates: write "
                               f"{missing[0]}: dzsym.Estimate(rate, gain=..., of=beta), or give  {line}")
        weights = [est.gain for est in self.observer.values()]
        if any(weight is None for weight in weights):
            self.fields.refuse("the standard V needs each observer state's weight P_j: write "
                               "Zhat_1: dzsym.Estimate(rate, gain=P_1, ...), or give  " + line)
        coupling = self.plant.coupling_columns()
        w, s_eps = self.unknowns.w, tuning_error(self.signals.s, self.layer)
        Phi_hat, Psi_hat = estimates[0], estimates[1:q + 1]
        self.derived["lyapunov"] = ("paper 000's candidate s_eps^2 Phi/(2 w) + (Phi - Phihat)^2/(2 gain) + sum "
                                    "(|Psi_i| - Psihat_i)^2/(2 gain_i) + sum_j |Psi_k(j)| P_j Ztilde_j^2/2"
                                    + (" + (u - uhat)^2/(2 gain) for " + ", ".join(str(e) for e in further)
                                       if further else "") + ", from the estimates, their gains and the observer's weights")

        def candidate(Phi, Psi, Z_tilde, unknowns):
            V = (s_eps**2 * Phi / (2 * w) + (Phi - Phi_hat) ** 2 / (2 * gains[0])
                 + sum((sp.Abs(ps) - ph) ** 2 / (2 * g) for ps, ph, g in zip(Psi, Psi_hat, gains[1:]))
                 + sum(sp.Abs(Psi[coupling[j]]) * weights[j] * z**2 for j, z in enumerate(Z_tilde)) / 2)
            for e, g in zip(further, gains[q + 1:]):
                V += (unknowns[self.estimates[e].of] - e) ** 2 / (2 * g)
            return V
        return candidate

    # -- the derivation and the loop ---------------------------------------------------------------
    def _design(self, law: AdaptiveLaw, parts) -> tuple:
        """The derivation's design symbols: the law's, then ``w``, the sets', the claims' and the known bounds."""
        used = set().union(*(sp.sympify(p).free_symbols for p in parts))
        order = [*law.design]
        if self.class_b:
            order.append(self.unknowns.w)
            order += [s for est in self.estimates.values() if est.within for s in est.within]
        order += [*self.claim_values, *KNOWN_BOUNDS]
        design = []
        for symbol in order:
            if symbol in used and symbol not in design:
                design.append(symbol)
        return tuple(design)

    def derivation(self, law: AdaptiveLaw, signals=None, *, name=None, claims=None) -> Derivation:
        """The pointwise derivation of the claims, built from ``law`` (read at ``signals``)."""
        signals = self.signals if signals is None else signals
        claims = self.claims if claims is None else tuple(claims)
        hypotheses = self.hypotheses if signals is self.signals else self._pieces(signals)[2]
        if self.class_b:
            Phi, Psi, w, Z_tilde = self.unknowns
            dynamics = {signals.s: filtered_error_rate(signals, Z_tilde, law.command, w=w, Phi=Phi, Psi=Psi)}
            dynamics.update(law.estimates)
            dynamics.update(zip(Z_tilde, observer_error_rates(signals, Z_tilde, list(law.observer.values()))))
            further = [est.of for est in self.estimates.values() if est.of is not None]
            V = self.lyapunov(Phi, Psi, Z_tilde, {u: u for u in further})
            unknowns = (Phi, *Psi, signals.d, *further)
        else:
            dynamics = class_a_dynamics(law, self.plant, signals, SLOPE)
            V = self.lyapunov(SLOPE)
            unknowns = (*self.plant.coefficients, self.plant.gain, SLOPE)
        parts = [*dynamics.values(), V, *(h.relation for h in hypotheses)]
        for claim in claims:
            parts += [claim.bound, *(h.relation for h in claim.extra), *([claim.lhs] if claim.lhs is not None else [])]
        design = self._design(law, parts)
        declared = {*dynamics, *signals.all, *unknowns, *design}
        for where, part in [("V", V), *((f"hypothesis {h.name!r}", h.relation) for h in hypotheses),
                            *((f"claim {c.id!r}", c.bound) for c in claims), *(("the law", r) for r in dynamics.values())]:
            stray = sorted(map(str, sp.sympify(part).free_symbols - declared))
            if stray:
                self.fields.refuse(f"{where} uses {', '.join(stray)}, which is neither a signal, an estimate, an "
                                   f"unknown nor a design value: add it to design_values={{..., {stray[0]}: 1.0}} "
                                   f"(a loop parameter) or claim_values={{..., {stray[0]}: 1.0}} (the claims' only)")
        return Derivation(
            name=name or self.fields.name, title=law.title, source=law.source, dynamics=dynamics, lyapunov=V,
            signals=signals.all, unknowns=unknowns, design=design, hypotheses=hypotheses, claims=claims,
        )

    def loop(self, law: AdaptiveLaw):
        """The closed loop of ``law`` on the example's plant, with the design values as defaults."""
        starts = {e: est.start for e, est in (*self.estimates.items(), *self.observer.items())}
        if not self.class_b:
            return class_a_closed_loop(
                law, self.example, self.signals, lam=self.pole, eps=self.layer, lyapunov_terms=self.lyapunov,
                slope=SLOPE, design_values=self.design_values, initial_estimates=starts,
                extra_outputs=self.outputs or None,
            )
        Phi, Psi, w, Z_tilde = self.unknowns
        plant = self.plant

        def physical(slope, z_tilde):  # V along the loop: Phi = 1/m, Psi = Theta/m, w the plant's input gain
            return self.lyapunov(1 / slope, [theta / slope for theta in plant.parameters], z_tilde,
                                 self.unknown_values).subs(w, plant.input_gain)
        loop = class_b_closed_loop(
            law, self.example, self.signals, lam=self.pole, eps=self.layer, sign_values={}, lyapunov_terms=physical,
            design_values=self.design_values, initial_estimates=starts, set_values=self.set_values,
            unknowns={"Phi": Phi, "Psi": Psi, "w": w, "Z_tilde": Z_tilde},
        )
        if self.unknown_values:
            loop = replace(loop, realization={**loop.realization, **self.unknown_values})
        return loop

    def finding(self, item) -> Derivation:
        if isinstance(item, Derivation):
            return item
        if not isinstance(item, Variant):
            self.fields.refuse(f"findings holds a {type(item).__name__}; give dzsym.Derivation or dzsym.Variant records")
        pieces = [k for k in ("command", "estimates", "observer", "hypotheses")
                  if k in self.fields.values and not callable(self.fields.values[k])]
        if pieces:
            self.fields.refuse(f"finding {item.name!r} reads the law at other signals, so {', '.join(pieces)} must be "
                               f"functions of the signals: write {pieces[0]}=lambda signals: ...")
        return self.derivation(self.law_at(item.signals), item.signals, name=item.name, claims=item.claims)

    # -- what is derived from the pieces ------------------------------------------------------
    def _signals(self) -> dict:
        """``{loop output name: its value in signal symbols}``: what a claim's terms may be read as."""
        named = {"s": self.signals.s, "d_over_m": self.signals.d / SLOPE}
        if self.layer is not None:
            named["s_eps"] = tuning_error(self.signals.s, self.layer)
        named.update(self.outputs)
        return named

    def _dissipation(self, V) -> Dissipation | None:
        """The rate inequality of the first claim expected proved, in the loop's names, if it reads as one.

        Its terms must each be ``-rate signal^2``, one ``gain^2 signal^2`` (a supply), ``-decay V`` or a
        lone ``offset`` (``V' <= -c V + d``), with rate, gain, decay and offset design or claim values.
        """
        claim = next((c for c in self.claims if c.expect == PROVED and not c.without and not c.extra), None)
        if claim is None:
            return None
        known = set(self.design_values) | set(self.claim_values)
        rates, supply, decay, offset = [], None, None, None
        for term in sp.Add.make_args(sp.sympify(claim.bound)):
            if term in known and offset is None:
                offset = str(term)
                continue
            if -term / V in known and decay is None:
                decay = str(-term / V)
                continue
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
        if (not rates and decay is None) or (offset is not None and decay is None):
            return None
        text = " - ".join(f"{g} {_SPOKEN.get(s, s)}^2" for g, s in rates)
        if decay is not None:
            text += (" - " if text else "") + f"{decay} V"
        if supply:
            text += f" + {supply[0]}^2 {_SPOKEN.get(supply[1], supply[1])}^2"
        if offset is not None:
            text += f" + {offset}"
        return Dissipation(rates=tuple(rates), supply=supply, decay=decay, offset=offset,
                           claim=f"{claim.id}: V' <= -{text}")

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

    def _presets(self) -> dict:
        starts = self.example.initial_estimates
        if self.class_b or not all(isinstance(v, int | float) for v in starts.values()):
            return {}
        return initial_estimate_presets(self.law, self.example)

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
        dissipation = self._pick("dissipation", lambda: self._dissipation(derivation.lyapunov),
                                 "read off the first claim expected proved")
        dissipation = dissipation(loop) if callable(dissipation) else dissipation
        first = dissipation[0] if isinstance(dissipation, tuple | list) else dissipation
        properties = self._pick(
            "properties",
            lambda: () if first is None else
            tuple(p for p in _PROPERTIES if not (first.grows and p == "lyapunov")) + (("ultimate",) if first.decay else ()),
            "every property the rate inequality gives" if dissipation is not None
            else "none: no claim reads as V' <= -sum rate signal^2 (declare dissipation=... to test properties)")
        parameters = {str(p) for p in loop.parameters}
        claim_numbers = {str(k): v for k, v in self.claim_values.items()}
        property_values = self._pick(
            "property_values",
            lambda: {n: claim_numbers[n] for n in (first.names[0] if first else ())
                     if n not in parameters and n in claim_numbers},
            "the claim values the rate inequality names")
        property_values = property_values(loop) if callable(property_values) else property_values
        uses_bounds = any(s in sp.sympify(h.relation).free_symbols for h in self.hypotheses for s in KNOWN_BOUNDS)
        # A claim value is a hypothesis value where it makes a hypothesis a condition on the design values
        # (HJI's gamma_inf and h), not where the hypothesis holds at every point (A3's Q_z beside B(x)).
        pointwise = {*self.signals.all, *self.estimates, *self.observer, *(self.unknowns.Z_tilde if self.class_b else ())}
        conditions = [sp.sympify(h.relation).free_symbols for h in self.hypotheses]
        conditions = [symbols for symbols in conditions if not symbols & pointwise]
        design_claims = {str(k): v for k, v in self.claim_values.items() if any(k in symbols for symbols in conditions)}
        hypothesis_values = self._pick(
            "hypothesis_values",
            lambda: {**(example.bounds.named_values() if uses_bounds else {}), **design_claims},
            "the known bounds m_min, m_max, rho (where a hypothesis uses them) and the claim values of the "
            "hypotheses on design values")
        state_box = self._pick("state_box", lambda: dict(example.state_box) or self._state_box(),
                               "the example's" if example.state_box else
                               "each plant state within the next whole number beyond |x(0)|")
        horizons = self._pick("horizons", lambda: example.horizons or DEFAULT_HORIZONS,
                              "the example's" if example.horizons else "the defaults (dzsym.derive.declare.DEFAULT_HORIZONS)")
        presets = self._pick("presets", self._presets, "every estimate at each of the example's initial estimates")
        design_conditions = self._pick("design_conditions", self._design_conditions,
                                       "the plant's linear part and each robust-gain hypothesis k >= rho/m_min")
        studies = values.get("studies", ())
        studies = tuple(studies(derivation) if callable(studies) else studies)
        options = {key: values[key] for key in ("tied_states", "design_ranges", "parameter_ranges", "preset", "state_spreads",
                                                "estimate_box", "benchmark", "projection_source") if key in values}
        if "parameter_ranges" not in options and example.parameter_ranges:
            options["parameter_ranges"] = {str(k): v for k, v in example.parameter_ranges.items()}
        elif "parameter_ranges" in options:
            options["parameter_ranges"] = {str(k): v for k, v in options["parameter_ranges"].items()}
        if "tied_states" not in options and example.tied_states:
            options["tied_states"] = dict(example.tied_states)
        declaration = Declaration(given=tuple(values), derived=dict(self.derived), where=self.fields.where,
                                  filter_pole=self.pole, boundary_layer=self.layer)
        findings = tuple(self.finding(item) for item in values.get("findings", ()))
        builder = self

        def rebuild(law: AdaptiveLaw) -> Case:
            """The case built again from ``law`` (a mutant): one edit reaches the proof and the loop."""
            return replace(case, derivations=(builder.derivation(law),), loop=builder.loop(law), law=law, studies=())

        case = Case(
            name=self.fields.name, title=values["title"], source=values["source"],
            derivations=(derivation, *findings), loop=loop, bounds=example.bounds,
            state_box=state_box, properties=tuple(properties), property_values=dict(property_values),
            dissipation=dissipation, horizons=horizons, presets=dict(presets), studies=studies,
            design_conditions=design_conditions, hypothesis_values=dict(hypothesis_values),
            law=self.law, rebuild=rebuild, declaration=declaration, **options,
        )
        return case
