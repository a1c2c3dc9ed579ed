"""One declaration per law: the :class:`Case` every stage of dzsym takes as an object.

A law module (bundled in ``derivations/`` or a user's file) declares one ``CASE``; the provers read
its derivations and studies, code generation and simulation its closed loop, the property tests its
claimed properties, state box, dead-zone bounds and horizons, and the report all of them. Library
code never looks a law up by name: :func:`dzsym.load.load_cases` turns a name or a file into cases.

Notes
-----
A case whose derivation and closed loop are written separately (a plant of neither class A nor
class B) is checked for agreement: :func:`check_agreement` differentiates each derivation state,
written as an expression of the loop (``loop.realization``), along the loop's right-hand side at
random points and compares it with the derivation's rate there. The class A and class B builders
(:mod:`dzsym.derive.class_a`, :mod:`dzsym.derive.class_b`) write that map themselves.
"""

from __future__ import annotations

import functools
import math
import random
from dataclasses import dataclass, field

import sympy as sp

from dzsym.derive.closed_loop import ClosedLoop
from dzsym.derive.derivation import PROVED, Derivation
from dzsym.derive.notebook import case_html
from dzsym.errors import DerivationError, ModelError
from dzsym.files import require_safe_name
from dzsym.model.deadzone import DeadZoneBounds
from dzsym.model.examples import Horizons

__all__ = [
    "PROPERTY_NAMES",
    "STATE_SPREADS",
    "Agreement",
    "Benchmark",
    "Case",
    "DesignCheck",
    "Dissipation",
    "Preset",
    "Study",
    "check_agreement",
    "property_parts",
    "property_terms",
]

#: The claimed properties a case may name (see :mod:`dzsym.testing.properties`): each follows from
#: the case's proved rate inequality (:class:`Dissipation`) and the form of ``V``.
#: ``{(loop id, derivations id, ranges, values, preset): (loop, derivations)}``: design ranges already checked
#: (the objects kept, so an id reused by another object is never taken for it).
_RANGES_CHECKED: dict = {}
#: How many times its box each state is widened where a pointwise claim is read between the states
#: runs visit (:func:`dzsym.testing.properties.check_rate_at_states`), a decade in three steps: a claim
#: proved for every state holds far from the papers' boxes too, and there a small regressor (theorem
#: 1's ``Z_hat_1``, within 0.02 in its box) grows large enough for a mistyped term beside it to show.
STATE_SPREADS = (1.0, 3.0, 10.0)

PROPERTY_NAMES = ("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate", "dissipation_windows", "ultimate")


def _require_interval(where: str, box) -> None:
    """``box`` must be ``(low, high)``, two finite numbers with ``low <= high``."""
    def finite(x) -> bool:
        try:
            return not isinstance(x, bool | str) and math.isfinite(float(x))
        except (TypeError, ValueError):
            return False

    if not isinstance(box, tuple | list) or len(box) != 2 or not all(finite(x) for x in box):
        raise DerivationError(f"{where}={box!r} must be (low, high), two finite numbers")
    if box[0] > box[1]:
        raise DerivationError(f"{where}={tuple(box)!r} is inverted: low {box[0]!r} > high {box[1]!r}")


@dataclass(frozen=True)
class Dissipation:
    """A proved rate inequality along the loop, in the loop's own names, for the property checks.

    ``V' <= -sum_i rate_i signal_i^2 - decay V + offset + gain^2 supply^2``: the claim (W1, T1, T2
    with their ``-Z_tilde^T D Q_z Z_tilde/2 <= 0`` dropped, Sato's S1, a sigma-modification law's
    ``V' <= -c0 V + d0``) read as numbers along a run. The property checks integrate it (``V(t) +
    int_0^t (sum rate_i signal_i^2 + decay V) <= V(0) + offset t + gain^2 int_0^t supply^2``), derive
    from it the level sets, the energy bound and ``V(t) <= V(0)``, and, with a decay rate, the
    comparison lemma ``V(t) <= V(0) e^{-decay t} + (offset/decay)(1 - e^{-decay t})`` (``ultimate``).

    Parameters
    ----------
    rates : tuple of (str, str)
        ``(rate, signal)`` pairs: ``rate`` a loop parameter or a name in the case's
        ``property_values`` (``"k_d"``, ``"h"``, ``"delta"``), ``signal`` a loop output (``"s_eps"``).
        May be empty when ``decay`` is given.
    supply : (str, str), optional
        ``(gain, signal)`` of a supply term ``gain^2 signal^2`` (Sato's ``gamma_inf^2 (d/m)^2``);
        without one (and without an offset), ``V`` is nonincreasing.
    claim : str
        The claim and its statement, named in every property result's ``source``
        (``"W1: V' <= -k_d s_eps^2"``); the text before its first ``:`` is its id (``W1``), which a
        second inequality's properties are named by (``rate@G2``).
    decay, offset : str, optional
        The names (loop parameters or ``property_values``) of ``c`` and ``d`` in ``V' <= -c V + d``:
        ultimate boundedness, with the ultimate bound ``d/c``. An offset alone (``V' <= -k s^2 + d``)
        is integrated like a supply.
    source : str, optional
        Where the claim is proved (its paper's equations); the derivation's source by default.

    Examples
    --------
    >>> Dissipation(rates=(("k_d", "s_eps"),), claim="W1: V' <= -k_d s_eps^2")  # doctest: +SKIP
    >>> Dissipation(rates=(), decay="c0", offset="d0", claim="G1: V' <= -c0 V + d0")  # doctest: +SKIP
    """

    rates: tuple
    claim: str
    supply: tuple | None = None
    decay: str | None = None
    offset: str | None = None
    source: str = ""

    def __post_init__(self):
        rates = tuple(tuple(pair) for pair in self.rates)
        if (not rates and self.decay is None) or any(
                len(pair) != 2 or not all(isinstance(x, str) for x in pair) for pair in rates):
            raise DerivationError(f"dissipation rates={self.rates!r} must be (rate name, signal name) pairs, "
                                  "e.g. (('k_d', 's_eps'),) (or empty with a decay rate)")
        object.__setattr__(self, "rates", rates)
        if self.supply is not None:
            supply = tuple(self.supply)
            if len(supply) != 2 or not all(isinstance(x, str) for x in supply):
                raise DerivationError(f"dissipation supply={self.supply!r} must be (gain name, signal name)")
            object.__setattr__(self, "supply", supply)
        for role in ("decay", "offset"):
            value = getattr(self, role)
            if value is not None and (not isinstance(value, str) or not value):
                raise DerivationError(f"dissipation {role}={value!r} must be the name of a loop parameter or a "
                                      "property value")

    @property
    def id(self) -> str:
        """The claim's id: the text of ``claim`` before its first ``:``."""
        return self.claim.split(":", 1)[0].strip()

    @property
    def names(self) -> tuple:
        """``(rate and gain names, signal names)`` the inequality uses (decay and offset among the first)."""
        pairs = self.rates + ((self.supply,) if self.supply else ())
        extra = tuple(x for x in (self.decay, self.offset) if x is not None)
        return tuple(p[0] for p in pairs) + extra, tuple(p[1] for p in pairs)

    @property
    def grows(self) -> bool:
        """Whether ``V`` may grow (a supply or an offset): ``V(t) <= V(0)`` is then not claimed."""
        return self.supply is not None or self.offset is not None


def property_parts(name: str) -> tuple:
    """``("rate", "G2")`` for ``"rate@G2"`` (the property of the inequality G2), ``("rate", None)`` for ``"rate"``."""
    base, _, which = name.partition("@")
    return base, (which or None)


@dataclass(frozen=True)
class Preset:
    """A named variant of a closed loop's defaults: parameter values and initial states, by name."""

    parameters: dict = field(default_factory=dict)
    initial_state: dict = field(default_factory=dict)
    description: str = ""


@dataclass(frozen=True)
class Study:
    """A weakest-condition question: the smallest ``parameter`` in ``[low, high]`` for which the claim holds.

    Decided by :func:`dzsym.prove.weakest.run_weakest_studies` (bisection on the prover), and
    compared with the paper's own condition ``paper_value``.
    """

    label: str
    derivation: Derivation
    claim_id: str
    parameter: sp.Symbol
    low: float
    high: float
    paper_value: float
    without: tuple = ()
    tolerance: float = 1e-3


@dataclass(frozen=True)
class Benchmark:
    """What ``dzsym bench`` compares a case's generated C with.

    Parameters
    ----------
    title : str
        How the benchmark tables name the problem.
    reference_c : path-like
        A hand-written C RK4 of the same closed loop (the interface of :mod:`dzsym.benchmarks.reference`).
    speedup_target : float
        The per-run speed-up over ``lambdify`` + ``solve_ivp`` the benchmark reports as met or missed.
    adaptive_speedup_target : float, optional
        The same for dzsym's compiled adaptive integrator (``dzsym_adaptive``), at equal or better accuracy.
    """

    title: str
    reference_c: object
    speedup_target: float
    adaptive_speedup_target: float | None = None


@dataclass(frozen=True)
class Case:
    """A law, declared once, with everything every stage needs.

    Parameters
    ----------
    name, title, source : str
        Identification; ``name`` names the generated folder and the report's rows.
    derivations : tuple of Derivation
        The pointwise derivations: the claims, the expected refutations (findings) and mutants.
    loop : ClosedLoop, optional
        The closed loop in plant coordinates, its defaults the design values (stated once, in the
        law's module). Without one, only ``verify`` applies.
    bounds : DeadZoneBounds or tuple of DeadZoneBounds, optional
        The known dead-zone bounds; sweeps and property tests draw ``b_r``, ``b_l`` and ``m`` in them.
        A loop with several input channels gives one per channel (:meth:`channel_bounds`), each
        channel's dead zone drawn in its own, independently.
    state_box : dict
        ``{state name: (low, high)}``: where initial plant (and observer) states are drawn.
    tied_states : dict
        ``{state name: other state name}``: a state drawn equal to another (copies of one physical state).
    estimate_box : (float, float)
        Where unprojected estimates start (projected ones start anywhere in their sets).
    state_spreads : tuple of float
        How many times the state and estimate boxes are widened where the claimed rate is read at
        sampled states (:data:`STATE_SPREADS` by default). A claim proved only on part of the state
        space (a hypothesis on a state that fails elsewhere) should keep them inside it: ``(1.0,)``
        reads the boxes themselves.
    design_ranges : dict
        ``{design value name: (low, high)}``: design values the property tests and sweeps draw too
        (``epsilon``, a gain), each within its range; both ends must keep every hypothesis of the
        claims that the design values keep (:meth:`design_check`), so a draw tests the claims, not a
        broken design.
    parameter_ranges : dict
        ``{true plant parameter name: (low, high)}``: what a controller on its target may assume of
        the plant's unknown parameters (the dead zone's are ``bounds``). The runtime monitor
        (:mod:`dzsym.codegen.monitor`) bounds ``V`` over them; each range holds the parameter's true
        value.
    properties : tuple of str
        The claimed properties to test along runs (:data:`PROPERTY_NAMES`).
    property_values : dict
        Design values the property checks need that the loop does not carry (``gamma_inf``, ``h``
        of Sato's dissipation inequality), by name.
    dissipation : Dissipation or tuple of Dissipation, optional
        The proved rate inequality in the loop's names (``V' <= -k_d s_eps^2``): the source of the
        ``lyapunov``, ``dissipation``, ``bounded`` (level sets of ``V``), ``energy``, ``rate`` and
        (with a decay rate) ``ultimate`` checks. Several are each checked: a property named
        ``"rate@G2"`` reads the inequality whose claim id is ``G2``, a plain name the first. The
        terms of ``V`` are read from the loop's ``V`` output, a sum of nonnegative terms
        (:func:`dzsym.testing.properties.lyapunov_terms`).
    horizons : Horizons, optional
    presets : dict
        ``{name: Preset}``: variants of the defaults (``"paper"`` projection sets, the papers' cases).
    preset : str, optional
        The preset that simulations, sweeps and property tests use unless told otherwise.
    studies : tuple of Study
    design_conditions : callable, optional
        ``design_conditions() -> list of ConditionResult``: the design-condition checks at the
        case's design values (``dzsym list``).
    benchmark : Benchmark, optional
        What ``dzsym bench`` compares the generated code with.
    hypothesis_values : dict
        ``{symbol name: number}`` for the symbols of the claims' hypotheses that are neither loop
        parameters nor realized by the loop (the known bounds ``m_min``, ``m_max``, ``rho``, claim-only
        design values such as ``gamma_inf``): with them every hypothesis that involves only numbers
        at the design values is checked by :meth:`design_check`.
    law : AdaptiveLaw, optional
        The law the derivations and the loop were built from (class A or B builders).
    rebuild : callable, optional
        ``rebuild(law) -> Case``: the case with its realized derivation and its loop built again from
        another law (the mutants of ``dzsym mutate``: one edit of the law reaches both the proof and
        the simulation).
    origin : str
        Where the case was declared (set by the loader; written into generated headers).
    declaration : Declaration, optional
        For a case made by :func:`dzsym.derive.declare.declare`: which fields were given, which
        derived, and the file and line of the declaration (``dzsym list FILE`` prints it).
    """

    name: str
    title: str
    source: str
    derivations: tuple
    loop: ClosedLoop | None = None
    bounds: DeadZoneBounds | None = None
    state_box: dict = field(default_factory=dict)
    tied_states: dict = field(default_factory=dict)
    estimate_box: tuple = (0.35, 0.85)
    state_spreads: tuple = STATE_SPREADS
    design_ranges: dict = field(default_factory=dict)
    parameter_ranges: dict = field(default_factory=dict)
    properties: tuple = ()
    property_values: dict = field(default_factory=dict)
    dissipation: Dissipation | tuple | None = None
    horizons: Horizons | None = None
    presets: dict = field(default_factory=dict)
    preset: str | None = None
    studies: tuple = ()
    design_conditions: object = None
    benchmark: Benchmark | None = None
    hypothesis_values: dict = field(default_factory=dict)
    law: object = None
    rebuild: object = None
    origin: str = ""
    projection_source: str = ""
    declaration: object = None

    def __post_init__(self):
        require_safe_name("case name", self.name, DerivationError)  # it names generate's DIR/<name>/
        for role in ("derivations", "properties", "studies"):
            value = getattr(self, role)
            if value is None or isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
                raise DerivationError(f"case {self.name!r}: {role}={value!r} must be a tuple (or list)")
            object.__setattr__(self, role, tuple(value))
        for role in ("state_box", "tied_states", "design_ranges", "parameter_ranges", "presets", "property_values", "hypothesis_values"):
            if not isinstance(getattr(self, role), dict):
                raise DerivationError(f"case {self.name!r}: {role}={getattr(self, role)!r} must be a dict")
        for label, box in [*((f"state_box[{k!r}]", v) for k, v in self.state_box.items()),
                           ("estimate_box", self.estimate_box)]:
            _require_interval(f"case {self.name!r}: {label}", box)
        spreads = self.state_spreads
        if (not isinstance(spreads, tuple | list) or not spreads or
                not all(isinstance(x, int | float) and not isinstance(x, bool) and 0 < x < float("inf") for x in spreads)):
            raise DerivationError(f"case {self.name!r}: state_spreads={spreads!r} must be a non-empty tuple of "
                                  "positive numbers")
        object.__setattr__(self, "state_spreads", tuple(float(x) for x in spreads))
        for item in self.derivations:
            if not isinstance(item, Derivation):
                raise DerivationError(f"case {self.name!r}: derivations holds a {type(item).__name__}, "
                                      "not a dzsym Derivation")
        names = [d.name for d in self.derivations]
        if len(names) != len(set(names)):
            raise DerivationError(f"case {self.name!r}: duplicate derivation names {names}")
        if self.loop is not None and not isinstance(self.loop, ClosedLoop):
            raise DerivationError(f"case {self.name!r}: loop is a {type(self.loop).__name__}, not a ClosedLoop")
        if isinstance(self.dissipation, list | tuple):
            several = tuple(self.dissipation)
            object.__setattr__(self, "dissipation", several if several else None)
        unknown = [p for p in self.properties if property_parts(p)[0] not in PROPERTY_NAMES]
        if unknown:
            raise DerivationError(f"case {self.name!r}: unknown properties {unknown}; known: {list(PROPERTY_NAMES)}")
        if self.loop is not None:
            self._check_loop_fields()
        elif self.properties or self.presets or self.state_box:
            raise DerivationError(f"case {self.name!r} declares properties, presets or a state box but no loop")
        if self.preset is not None and self.preset not in self.presets:
            raise DerivationError(f"case {self.name!r}: preset={self.preset!r} is not one of {sorted(self.presets)}")

    def _check_loop_fields(self) -> None:
        states = {str(s) for s in self.loop.states}
        parameters = {str(p) for p in self.loop.parameters}
        stray = sorted(set(self.state_box) - states)
        if stray:
            raise DerivationError(f"case {self.name!r}: state_box names {stray}, which are not states of the loop")
        for copy, original in self.tied_states.items():
            if copy not in states or original not in states:
                raise DerivationError(f"case {self.name!r}: tied_states {copy!r} -> {original!r} names a "
                                      "state the loop does not have")
        for label, preset in self.presets.items():
            if not isinstance(preset, Preset):
                raise DerivationError(f"case {self.name!r}: preset {label!r} is a {type(preset).__name__}, "
                                      "not a Preset")
            bad = sorted(set(preset.parameters) - parameters) + sorted(set(preset.initial_state) - states)
            if bad:
                raise DerivationError(f"case {self.name!r}: preset {label!r} names {bad}, which are neither "
                                      "parameters nor states of the loop")
        self._check_design_ranges(parameters)
        self._check_parameter_ranges(parameters)
        if self.properties and (self.bounds is None or self.horizons is None):
            raise DerivationError(f"case {self.name!r} claims properties but has no dead-zone bounds or horizons")
        if self.bounds is not None:
            self.channel_bounds()
        needs = sorted(set(self.properties) - {"in_sets"})
        if needs and self.dissipation is None:
            raise DerivationError(f"case {self.name!r} claims {needs}, which follow from its rate inequality: "
                                  "declare dissipation=dzsym.Dissipation(rates=(('k_d', 's_eps'),), claim=...)")
        for law in self.dissipations:
            if not isinstance(law, Dissipation):
                raise DerivationError(f"case {self.name!r}: dissipation holds a {type(law).__name__}, "
                                      "not a dzsym Dissipation")
        ids = [law.id for law in self.dissipations]
        if len(ids) != len(set(ids)):
            raise DerivationError(f"case {self.name!r}: two dissipation inequalities share the claim id in {ids}")
        for name in self.properties:
            base, which = property_parts(name)
            if which is not None and which not in ids:
                raise DerivationError(f"case {self.name!r}: property {name!r} names the inequality {which!r}, but "
                                      f"the case's dissipation inequalities are {ids}")
            law = self.dissipation_of(name) if self.dissipations else None
            if law is None:
                continue
            if base == "lyapunov" and law.grows:
                raise DerivationError(f"case {self.name!r} claims {name!r} (V nonincreasing) but its rate "
                                      "inequality has a supply term or an offset: claim 'dissipation' instead")
            if base == "ultimate" and law.decay is None:
                raise DerivationError(f"case {self.name!r} claims {name!r} (the comparison lemma) but its rate "
                                      f"inequality {law.id} has no decay rate: declare Dissipation(decay=..., "
                                      "offset=...) for V' <= -c V + d")
        for law in self.dissipations:
            rates, signals = law.names
            known = parameters | set(self.property_values)
            missing = sorted(set(rates) - known) + sorted(set(signals) - set(self.loop.outputs))
            if missing:
                raise DerivationError(f"case {self.name!r}: dissipation {law.id} names {missing}, which are "
                                      "neither loop parameters, property_values nor loop outputs")
            if "V" not in self.loop.outputs:
                raise DerivationError(f"case {self.name!r} declares a dissipation inequality but its loop has "
                                      "no 'V' output")

    @property
    def dissipations(self) -> tuple:
        """Every declared rate inequality (:class:`Dissipation`), the first the one plain property names read."""
        law = self.dissipation
        if law is None:
            return ()
        return tuple(law) if isinstance(law, tuple) else (law,)

    def dissipation_of(self, name: str) -> Dissipation:
        """The inequality property ``name`` reads: ``"rate@G2"`` G2's, a plain name the first's."""
        _, which = property_parts(name)
        laws = self.dissipations
        if not laws:
            raise ModelError(f"case {self.name!r} claims {name!r} but declares no dissipation inequality")
        if which is None:
            return laws[0]
        for law in laws:
            if law.id == which:
                return law
        raise ModelError(f"case {self.name!r} has no dissipation inequality {which!r}; it has "
                         f"{[law.id for law in laws]}")

    def _check_parameter_ranges(self, parameters) -> None:
        dead_zone = {str(p) for p in self.loop.dead_zone_parameters}
        for name, bounds in self.parameter_ranges.items():
            label = f"case {self.name!r}: parameter_ranges[{name!r}]"
            if name not in parameters or name in dead_zone:
                raise DerivationError(f"{label}: {name!r} is not a true plant parameter of the loop (the dead "
                                      "zone's ranges are bounds=DeadZoneBounds(...))")
            try:
                low, high = (float(b) for b in bounds)
            except (TypeError, ValueError):
                raise DerivationError(f"{label}={bounds!r} must be (low, high) numbers") from None
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise DerivationError(f"{label}=({low!r}, {high!r}) must be finite with low < high")
            true = float(self.loop.parameter_vector()[[str(p) for p in self.loop.parameters].index(name)])
            if not low <= true <= high:
                raise DerivationError(f"{label}=({low!r}, {high!r}) does not hold the parameter's true value {true!r}")

    def _check_design_ranges(self, parameters) -> None:
        # A case is rebuilt with dataclasses.replace often (presets, mutants' rebuilds) around one loop:
        # the same ranges on the same loop and values are checked once.
        ranges = tuple(sorted((k, tuple(v)) for k, v in self.design_ranges.items()))
        key = (id(self.loop), id(self.derivations), ranges, tuple(sorted(self.hypothesis_values.items())), self.preset)
        hit = _RANGES_CHECKED.get(key)
        if hit is not None and hit[0] is self.loop and hit[1] is self.derivations:
            return
        self._check_design_ranges_now(parameters)
        _RANGES_CHECKED[key] = (self.loop, self.derivations)

    def _check_design_ranges_now(self, parameters) -> None:
        for name, bounds in self.design_ranges.items():
            if name not in parameters:
                raise DerivationError(f"case {self.name!r}: design_ranges names {name!r}, which is not a parameter "
                                      f"of the loop")
            try:
                low, high = (float(b) for b in bounds)
            except (TypeError, ValueError):
                raise DerivationError(f"case {self.name!r}: design_ranges[{name!r}]={bounds!r} must be "
                                      "(low, high) numbers") from None
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise DerivationError(f"case {self.name!r}: design_ranges[{name!r}]=({low!r}, {high!r}) must be "
                                      "finite with low < high")
            for end in (low, high):
                try:
                    self.loop.parameter_vector({name: end})
                except ModelError as error:
                    raise DerivationError(f"case {self.name!r}: design_ranges[{name!r}] end {end!r}: {error}") from None
                # A hypothesis the design values already break (a mutant's) is not the range's doing.
                kept = {row.name for row in self.design_check(names={name}) if row.holds}
                broken = [row for row in self.design_check({name: end}, names={name})
                          if not row.holds and row.name in kept]
                if broken:
                    raise DerivationError(f"case {self.name!r}: design_ranges[{name!r}] end {end!r} breaks "
                                          f"{broken[0]}")

    # -- what each stage asks of a case ------------------------------------------------------
    def _repr_html_(self) -> str:
        return case_html(self)

    @property
    def claims(self) -> list:
        """``(derivation, claim)`` for every claim of every derivation."""
        return [(d, c) for d in self.derivations for c in d.claims]

    @property
    def realized(self) -> tuple:
        """The derivations the loop realizes: those with a claim expected to be proved.

        Findings and mutants (every claim expected refuted) vary the law or its structure on
        purpose, so they are not the loop's derivation.
        """
        return tuple(d for d in self.derivations if any(c.expect == PROVED for c in d.claims))

    def agreement(self, **options) -> list:
        """:func:`check_agreement` of each realized derivation with the loop (empty without a loop).

        Every derivation's rates are compared with the loop's; its candidate ``V`` with the loop's
        ``V`` output only where it is the loop's candidate (:attr:`loop_candidates`).
        """
        if self.loop is None:
            return []
        candidates = self.loop_candidates
        return [check_agreement(d, self.loop, candidate=d in candidates, **options) for d in self.realized]

    @property
    def loop_candidates(self) -> tuple:
        """The realized derivations whose candidate is the loop's ``V``: those that say so
        (``loop_candidate=True``), or, when none does, every one that does not say otherwise."""
        said = tuple(d for d in self.realized if d.loop_candidate is True)
        return said or tuple(d for d in self.realized if d.loop_candidate is None)

    def design_check(self, parameters: dict | None = None, *, preset: str | None = None, names=None) -> list:
        """Each hypothesis of the realized derivations evaluated at the loop's design values.

        The loop's defaults (with ``preset``, the case's own by default, and ``parameters`` over
        them, by name), its
        realization (``m`` is the true slope, ``Phi = 1/m`` ...) and :attr:`hypothesis_values` are
        substituted; a hypothesis left with no free symbol is ``holds`` or ``violated``, one that still
        depends on a state or signal (``|d| <= rho``) is not a condition on the design values and is
        left out. With ``names``, only the hypotheses that mention one of them are read. Returns
        :class:`DesignCheck` rows.
        """
        if self.loop is None:
            return []
        loop = self.loop
        values = dict(zip(loop.parameters, loop.parameter_vector({**self.preset_values(preset).parameters,
                                                                   **(parameters or {})})))
        by_name = {str(k): v for k, v in values.items()}
        by_name.update(self.hypothesis_values)
        rows, seen = [], set()
        for derivation in self.realized:
            for hypothesis in derivation.hypotheses:
                if hypothesis.name in seen:
                    continue
                if names is not None and not {str(x) for x in sp.sympify(hypothesis.relation).free_symbols} & names:
                    continue
                seen.add(hypothesis.name)
                relation = sp.sympify(hypothesis.relation).xreplace(loop.realization)
                numbers = {s: by_name[str(s)] for s in relation.free_symbols if str(s) in by_name}
                decided = relation.xreplace({s: _rational(v) for s, v in numbers.items()})
                if decided.free_symbols or decided not in (sp.true, sp.false):
                    continue
                rows.append(DesignCheck(hypothesis.name, derivation.name, str(hypothesis.relation),
                                        bool(decided == sp.true), {str(k): float(v) for k, v in numbers.items()}))
        return rows

    def design_extremes(self, parameters: dict | None = None, *, preset: str | None = None,
                        hypothesis_values: dict | None = None) -> dict:
        """``{name: value}``: each design value of the law that a hypothesis bounds, moved to that bound.

        The claims hold for every design value their hypotheses allow, so the edge of that set is
        where a property test has the least slack to hide a mistake in (``k* = rho/m_min`` for the
        robust gain). Hypotheses are taken in order, each design value solved for with the others at
        their current values (the loop's defaults, ``preset`` and ``parameters``, then the edges
        already found); the bound nearest the current value is used. A design value no hypothesis
        bounds, or one whose bound is not a finite number, is left out. ``hypothesis_values`` replaces
        :attr:`hypothesis_values` (tighter known bounds than the case declares, say).
        """
        if self.loop is None or self.law is None:
            return {}
        loop = self.loop
        values = dict(zip(loop.parameters, loop.parameter_vector({**self.preset_values(preset).parameters,
                                                                   **(parameters or {})})))
        by_name = {str(k): v for k, v in values.items()}
        by_name.update(self.hypothesis_values if hypothesis_values is None else hypothesis_values)
        design = [str(d) for d in self.law.design if d in loop.parameters]
        edges = {}
        for derivation in self.realized:
            for hypothesis in derivation.hypotheses:
                relation = sp.sympify(hypothesis.relation).xreplace(loop.realization)
                for name in design:
                    symbol = next((s for s in relation.free_symbols if str(s) == name), None)
                    if symbol is None:
                        continue
                    others = {s: _rational(by_name[str(s)]) for s in relation.free_symbols
                              if s is not symbol and str(s) in by_name}
                    alone = relation.xreplace(others)
                    if alone.free_symbols != {symbol}:
                        continue
                    try:
                        allowed = sp.solve_univariate_inequality(alone, symbol, relational=False)
                    except (NotImplementedError, ValueError, TypeError):
                        continue
                    ends = [e for e in (allowed.inf, allowed.sup) if e.is_finite and e.is_real]
                    if not ends:
                        continue
                    current = float(by_name[name])
                    edge = float(min(ends, key=lambda e: abs(float(e) - current)))
                    edges[name] = edge
                    by_name[name] = edge
        return edges

    def channel_bounds(self) -> tuple:
        """``((InputChannel, DeadZoneBounds), ...)``: each input channel of the loop with its known bounds.

        A single-input loop's one channel takes ``bounds``; a multi-input loop's channels take
        ``bounds[j]``, so a sweep draws each channel's dead zone in its own bounds.
        """
        channels = self.require_loop("drawn").channels
        bounds = self.bounds if isinstance(self.bounds, tuple) else (self.bounds,)
        if len(bounds) != len(channels) or not all(isinstance(b, DeadZoneBounds) for b in bounds):
            raise DerivationError(f"case {self.name!r}: bounds={self.bounds!r} must be one DeadZoneBounds per input "
                                  f"channel of the loop ({len(channels)}: {[c.law for c in channels]})")
        return tuple(zip(channels, bounds))

    def require_loop(self, stage: str) -> ClosedLoop:
        """The closed loop, or a clear error saying the case has none for ``stage``."""
        if self.loop is None:
            where = f" ({self.origin})" if self.origin else ""
            raise DerivationError(
                f"case {self.name!r}{where} declares no closed loop, so it cannot be {stage}: declare a "
                "dzsym.Case with loop=... (see docs/TOUR.md)"
            )
        return self.loop

    def preset_values(self, name: str | None = None) -> Preset:
        """The preset ``name`` (default: the case's own ``preset``; none gives the loop's defaults)."""
        name = self.preset if name is None else name
        if name is None:
            return Preset()
        if name not in self.presets:
            raise ModelError(f"case {self.name!r} has no preset {name!r}; it has {sorted(self.presets) or 'none'}")
        return self.presets[name]



@functools.lru_cache(maxsize=4096, typed=True)
def _rational(value):
    """``sp.nsimplify(value, rational=True)``, remembered: every hypothesis and every design check reads the
    same few design values, and the search behind nsimplify (mpmath's identify) is slow."""
    return sp.nsimplify(value, rational=True)

@dataclass(frozen=True)
class DesignCheck:
    """One hypothesis of a claim at the design values: ``holds`` or not, with the numbers it was read at."""

    name: str
    derivation: str
    relation: str
    holds: bool
    values: dict

    def __str__(self):
        verdict = "holds" if self.holds else "BROKEN"
        numbers = ", ".join(f"{k} = {v:.4g}" for k, v in sorted(self.values.items()))
        return f"{self.name!r} ({self.relation}) {verdict} at the design values ({numbers})"


#: How many characters of an expression a disagreement shows (a backstepping step's rate runs to pages).
_SHOWN = 160


def _shown(expr) -> str:
    text = str(expr)
    return text if len(text) <= _SHOWN else text[:_SHOWN] + " ..."


@dataclass(frozen=True)
class Agreement:
    """The outcome of :func:`check_agreement`: the largest relative gap between derivation and loop.

    ``state`` names where the gap is: a state whose rate differs, or ``"V (the simulated candidate)"``
    when the derivation's candidate is not the loop's ``V`` output; ``claimed`` and ``expected`` are
    the derivation's and the loop's expressions there (the loop's written in the derivation's
    symbols where they are its states), and ``claimed_value``, ``expected_value`` their values at
    ``point``. ``candidate`` says whether the derivation's candidate was compared at all.
    """

    holds: bool
    worst: float
    derivation: str
    state: str
    point: dict
    points: int
    tolerance: float
    claimed: str = ""
    expected: str = ""
    claimed_value: float = float("nan")
    expected_value: float = float("nan")
    candidate: bool = True

    def __str__(self):
        verdict = "agree" if self.holds else "DISAGREE"
        compared = "rates and candidate V" if self.candidate else "rates (its own candidate V is not the loop's)"
        text = (f"derivation {self.derivation!r} and its loop {verdict} ({compared}): largest relative gap "
                f"{self.worst:.3g} in the {'rate of ' if not self.state.startswith('V ') else ''}{self.state} over "
                f"{self.points} random points (tolerance {self.tolerance:g})")
        if not self.holds and self.claimed:
            text += (f"; the derivation's is {self.claimed} = {self.claimed_value:.6g}, the loop's is "
                     f"{self.expected} = {self.expected_value:.6g}")
        return text


def _random_point(loop: ClosedLoop, rng: random.Random) -> dict:
    point = {loop.time: sp.Float(rng.uniform(0.0, 10.0))}
    for state in loop.states:
        point[state] = sp.Float(rng.uniform(-2.0, 2.0))
    for parameter in loop.parameters:
        nominal = float(loop.defaults[parameter])
        # Near the design values (keeping signs), so assumptions such as positivity still hold.
        point[parameter] = sp.Float(nominal * rng.uniform(0.8, 1.25) if nominal else rng.uniform(-0.1, 0.1))
    return point


def _real(value) -> float:
    value = complex(value)
    return value.real if value.imag == 0 else float("nan")


def check_agreement(derivation: Derivation, loop: ClosedLoop, *, points: int = 12, seed: int = 0,
                    tolerance: float = 1e-9, candidate: bool = True) -> Agreement:
    """Check that a derivation's rates are the closed loop's error dynamics.

    Parameters
    ----------
    derivation : Derivation
    loop : ClosedLoop
        With ``loop.realization``: every symbol of the derivation's rates and of its Lyapunov
        candidate (states, signals, unknowns, design parameters) as an expression of the loop's
        time, states and parameters. A symbol missing from it must be a loop parameter or state of
        the same name.
    points : int
        Random points (time, states, parameters near their defaults).
    tolerance : float
        On ``|derivation rate - d/dt realization| / max(1, |d/dt realization|)``. Both sides are
        evaluated by sympy at points of double precision, so the gap of two equal expressions is
        rounding, ~1e-15; ``1e-9`` leaves a wide margin, and a retyped sign or factor is of order 1.
    candidate : bool
        Whether the derivation's candidate is the loop's: then the loop's ``V`` output (when it has
        one) must be the derivation's ``V`` too. A backstepping step's ``V1`` is its own, and only its
        rates are compared (:meth:`Case.agreement` decides from ``Derivation.loop_candidate``).

    Returns
    -------
    Agreement

    Raises
    ------
    DerivationError
        If a derivation symbol has no expression in the loop.
    """
    realization = dict(loop.realization)
    loop_symbols = {str(s): s for s in (*loop.states, *loop.parameters)}
    used = set().union(*(sp.sympify(r).free_symbols for r in derivation.dynamics.values())) | set(derivation.states)
    lyapunov = loop.outputs.get("V") if candidate else None
    if lyapunov is not None:  # the simulated V must be the proof's V, not a second copy
        used |= sp.sympify(derivation.lyapunov).free_symbols
    for symbol in used:
        if symbol not in realization:
            match = loop_symbols.get(str(symbol))
            if match is None:
                raise DerivationError(
                    f"derivation {derivation.name!r}: {symbol} has no expression in closed loop {loop.name!r}; "
                    "add it to the loop's realization (derivation symbol -> expression of the loop)"
                )
            realization[symbol] = match
    rhs = dict(zip(loop.states, loop.rhs))
    rng = random.Random(seed)
    worst = (0.0, "", {}, "", "", math.nan, math.nan)
    moved_rates = {}
    for state in derivation.dynamics:
        along = sp.sympify(realization[state])
        moved_rates[state] = sp.diff(along, loop.time) + sum(sp.diff(along, x) * rhs[x] for x in loop.states)
    for _ in range(points):
        point = _random_point(loop, rng)
        floats = {str(k): float(v) for k, v in point.items()}
        for state, rate in derivation.dynamics.items():
            expected = complex(moved_rates[state].xreplace(point).evalf(30))
            claimed = complex(sp.sympify(rate).xreplace(realization).xreplace(point).evalf(30))
            gap = abs(claimed - expected) / max(1.0, abs(expected))
            if not math.isfinite(gap):
                gap = math.inf
            if gap > worst[0] or not worst[1]:
                worst = (gap, str(state), floats, rate, f"d/dt({realization[state]})", _real(claimed), _real(expected))
        if lyapunov is not None:
            simulated = complex(sp.sympify(lyapunov).xreplace(point).evalf(30))
            proved = complex(sp.sympify(derivation.lyapunov).xreplace(realization).xreplace(point).evalf(30))
            gap = abs(proved - simulated) / max(1.0, abs(simulated))
            gap = gap if math.isfinite(gap) else math.inf
            if gap > worst[0]:
                worst = (gap, "V (the simulated candidate)", floats, derivation.lyapunov, lyapunov,
                         _real(proved), _real(simulated))
    gap, state, point, claimed, expected, claimed_value, expected_value = worst
    return Agreement(bool(gap <= tolerance), float(gap), derivation.name, state, point, points, tolerance,
                     _shown(claimed), _shown(expected), claimed_value, expected_value, lyapunov is not None)


def property_terms(case, loop, swap=None):
    """``(term, outputs)``: the case's dissipation inequality read on ``loop``.

    ``term(name)`` is a rate, gain or signal the inequality names as an expression of the loop (a loop
    parameter or state, a loop output, or a property value with its names resolved the same way);
    ``outputs`` are the loop's outputs, with ``swap`` applied to them (``{symbol: replacement}``). The
    property checks along runs and the runtime monitor both read the inequality through this one map.
    """
    swap = swap or {}
    by_name = {str(p): p for p in loop.parameters} | {str(x): x for x in loop.states}
    outputs = {name: sp.sympify(expr).xreplace(swap) for name, expr in loop.outputs.items()}
    numbers = {k: v for k, v in case.property_values.items() if not sp.sympify(v).free_symbols}

    def term(name):
        if name in by_name:
            return by_name[name]
        if name in outputs:
            return outputs[name]
        if name not in case.property_values:
            raise ModelError(f"case {case.name!r}: the dissipation inequality names {name!r}, which is neither a "
                             "loop parameter, state, output nor property value")
        expr = sp.sympify(case.property_values[name])
        return expr.xreplace({s: sp.sympify(numbers[str(s)]) if str(s) in numbers else
                              by_name.get(str(s), outputs.get(str(s), s)) for s in expr.free_symbols})
    return term, outputs
