"""The multi-input builder: a fully actuated Euler-Lagrange plant with a dead zone on every input.

The plant is ``M(q) q'' + C(q, q') q' + g(q) = u`` (:class:`~dzsym.model.mechanics.EulerLagrangePlant`),
each input through its own dead zone ``u_j = D_j(v_j) = m_j v_j + d_j(v_j)``, ``|d_j| <= rho_j``.
A law is written once, in the signal symbols of :func:`manipulator_signals` (the filtered errors
``s_j``, the regressor entries ``Y_ji``), as an :class:`~dzsym.derive.closed_loop.AdaptiveLaw` whose
command is a tuple (one per joint). From it :func:`manipulator_case` builds both:

- the pointwise derivation the provers decide: states ``s`` (with ``M s' = m o v + d - C s - Y theta``,
  Slotine and Li's error equation, declared as a ``mass`` block so that ``V'`` reads
  ``s^T (M s')``), the joints ``M`` depends on (rate ``q_k' = s_k + q_r_k'``) and the estimates,
  with ``V = s^T M s/2 + sum (thetahat_i - theta_i)^2/(2 gamma_i) + sum m_j (phihat_j - 1/m_j)^2/(2 eta_j)``;
  the term ``s^T (M'/2 - C) s`` of ``V'`` vanishes as a polynomial identity exactly when
  ``M' - 2C`` is skew-symmetric, the plant's fact checked for the user's ``M`` and ``C``
  (:meth:`~dzsym.model.mechanics.EulerLagrangePlant.skew_symmetry`, shown by ``dzsym list``);
- the closed loop in the joints' coordinates, with each channel's true dead zone, for code
  generation, simulation and sweeps (each channel's dead zone drawn in its own bounds).

``s = q~' + lambda q~``, ``q_r' = q_d' - lambda q~``, ``q_r'' = q_d'' - lambda q~'`` with one filter
pole ``lambda`` for every joint; the regressor is ``Y(q, q', q_r', q_r'')`` of the plant
(:meth:`~dzsym.model.mechanics.EulerLagrangePlant.regressor`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import sympy as sp

from dzsym.derive.case import Case
from dzsym.derive.closed_loop import AdaptiveLaw, ClosedLoop
from dzsym.derive.declaration import Estimate
from dzsym.derive.derivation import Derivation
from dzsym.errors import DerivationError
from dzsym.model.conditions import HOLDS, VIOLATED, ConditionResult
from dzsym.model.deadzone import dead_zone, prove_disturbance_bound
from dzsym.model.mechanics import EulerLagrangePlant

__all__ = [
    "MANIPULATOR",
    "ManipulatorSignals",
    "channel_symbols",
    "manipulator_case",
    "manipulator_derivation",
    "manipulator_law",
    "manipulator_loop",
    "manipulator_signals",
]

#: The plant class of a law for this builder (``AdaptiveLaw.plant_class``).
MANIPULATOR = "euler-lagrange"


@dataclass(frozen=True)
class ManipulatorSignals:
    """The pointwise symbols a manipulator law is written in.

    ``s`` the filtered errors, ``Y`` the regressor entries (n x p), ``d`` each channel's ``d_j(v_j)``,
    ``m`` each channel's slope, ``reference_rate`` the ``q_r_k'`` at the point.
    """

    s: tuple
    Y: sp.Matrix
    d: tuple
    m: tuple
    reference_rate: tuple


def manipulator_signals(plant: EulerLagrangePlant) -> ManipulatorSignals:
    """The signal symbols of ``plant``'s laws: ``s_j``, ``Y_ji``, ``d_j``, ``m_j``, ``qdot_r_j`` (j, i from 1)."""
    n, p = plant.joints, len(plant.theta)
    return ManipulatorSignals(
        s=tuple(sp.Symbol(f"s_{j + 1}", real=True) for j in range(n)),
        Y=sp.Matrix(n, p, lambda j, i: sp.Symbol(f"Y_{j + 1}_{i + 1}", real=True)),
        d=tuple(sp.Symbol(f"d_{j + 1}", real=True) for j in range(n)),
        m=tuple(sp.Symbol(f"m_{j + 1}", positive=True) for j in range(n)),
        reference_rate=tuple(sp.Symbol(f"qdot_r_{j + 1}", real=True) for j in range(n)),
    )


def channel_symbols(j: int) -> tuple:
    """``(b_r_j, b_l_j, m_r_j, m_l_j)``: the loop parameters of input channel ``j`` (from 1)."""
    return (sp.Symbol(f"b_r_{j}", real=True), sp.Symbol(f"b_l_{j}", real=True),
            sp.Symbol(f"m_r_{j}", real=True), sp.Symbol(f"m_l_{j}", real=True))


def _require_law(law: AdaptiveLaw, plant: EulerLagrangePlant, estimates: dict) -> None:
    if not isinstance(law.command, tuple) or len(law.command) != plant.joints:
        raise DerivationError(f"law {law.name!r}: command must be a tuple with one command per joint "
                              f"({plant.joints}), not {law.command!r}")
    missing = [str(e) for e in law.estimates if e not in estimates]
    if missing:
        raise DerivationError(f"law {law.name!r}: no Estimate(gain=..., of=...) declared for {missing}")


def _candidate(plant, signals, estimates, s, slopes, theta_values=None) -> sp.Expr:
    """``s^T M s / 2 + sum (e - of)^2 w/(2 gain)``, ``w = m_j`` for an estimate of ``1/m_j``, else 1."""
    mass = plant.mass if theta_values is None else plant.mass.xreplace(theta_values)
    S = sp.Matrix(s)
    V = (S.T * mass * S)[0, 0] / 2
    inverse_slopes = {1 / m: k for k, m in enumerate(signals.m)}
    for estimate, declared in estimates.items():
        target = sp.sympify(declared.of)
        if target in inverse_slopes:
            slope = slopes[inverse_slopes[target]]
            V += slope * (estimate - 1 / slope) ** 2 / (2 * declared.gain)
        else:
            value = target if theta_values is None else target.xreplace(theta_values)
            V += (estimate - value) ** 2 / (2 * declared.gain)
    return V


def manipulator_derivation(plant: EulerLagrangePlant, law: AdaptiveLaw, *, estimates: dict, hypotheses=(),
                           claims=(), name=None, title=None) -> Derivation:
    """The pointwise derivation of ``law`` on ``plant`` (see the module notes).

    Parameters
    ----------
    plant : EulerLagrangePlant
    law : AdaptiveLaw
        ``command`` a tuple (one per joint) in :func:`manipulator_signals`' symbols.
    estimates : dict
        ``{estimate: Estimate(rate, gain=..., of=theta_i or 1/m_j)}``: each estimate's gain and the
        unknown it estimates (for ``V``).
    hypotheses, claims : tuple
    """
    _require_law(law, plant, estimates)
    signals = manipulator_signals(plant)
    n = plant.joints
    S = sp.Matrix(signals.s)
    qdot = S + sp.Matrix(signals.reference_rate)
    coriolis = plant.coriolis.xreplace(dict(zip(plant.qdot, qdot)))
    commands = sp.Matrix([sp.sympify(c) for c in law.command])
    inputs = sp.Matrix([signals.m[j] * commands[j] + signals.d[j] for j in range(n)])
    force = (inputs - coriolis * S - signals.Y * sp.Matrix(plant.theta)).applyfunc(sp.expand)
    det = sp.expand(plant.mass.det())
    s_rate = (plant.mass.adjugate() * force).applyfunc(lambda e: sp.expand(e) / det)
    joints = [qk for qk in plant.q if any(qk in e.free_symbols for e in plant.mass)]
    dynamics = {signals.s[j]: s_rate[j] for j in range(n)}
    dynamics.update({qk: signals.s[k] + signals.reference_rate[k] for k, qk in enumerate(plant.q) if qk in joints})
    dynamics.update({e: sp.sympify(r) for e, r in law.estimates.items()})
    V = _candidate(plant, signals, estimates, signals.s, signals.m)
    states = set(dynamics)
    used = set().union(*(sp.sympify(e).free_symbols for e in [*dynamics.values(), V]))
    sig = [x for x in (*signals.reference_rate, *signals.Y, *signals.d) if x in used]
    unknowns = (*plant.theta, *signals.m)
    parts = [h.relation for h in hypotheses] + [c.bound for c in claims]
    design = list(law.design)
    for symbol in sorted(set().union(*(sp.sympify(e).free_symbols for e in parts), used), key=str):
        if symbol not in states and symbol not in sig and symbol not in unknowns and symbol not in design \
                and symbol not in set(signals.s) | set(signals.Y) | set(signals.d) | set(signals.reference_rate):
            design.append(symbol)
    return Derivation(
        name=name or law.name, title=title or law.title, source=law.source, dynamics=dynamics, lyapunov=V,
        signals=tuple(sig), unknowns=unknowns, design=tuple(design), hypotheses=tuple(hypotheses),
        claims=tuple(claims), mass=(signals.s, plant.mass), loop_candidate=True,
    )


def manipulator_loop(plant: EulerLagrangePlant, law: AdaptiveLaw, *, estimates: dict, reference: tuple,
                     filter_pole, design_values: dict, dead_zones: tuple, initial_state: tuple,
                     extra_outputs: dict | None = None, name=None) -> ClosedLoop:
    """The closed loop of ``law`` on ``plant``: joints, velocities, then the estimates.

    Parameters
    ----------
    reference : tuple of Expr
        ``q_d_j(t)`` per joint.
    filter_pole : Symbol
        ``lambda`` among ``design_values``.
    dead_zones : tuple of DeadZone
        Each channel's true dead zone (its values are the loop's defaults of ``b_r_j``, ...).
    initial_state : tuple of float
        ``(q(0), q'(0))``, 2n numbers.
    extra_outputs : dict, optional
        Further outputs ``{name: Expr}`` in the design symbols (a claim's constant supply term).
    """
    _require_law(law, plant, estimates)
    signals = manipulator_signals(plant)
    n, t = plant.joints, plant.time
    lam = filter_pole
    physical = {k: sp.sympify(v) for k, v in plant.parameters.items()}
    q, qdot = sp.Matrix(plant.q), sp.Matrix(plant.qdot)
    q_d = sp.Matrix([sp.sympify(r) for r in reference])
    q_tilde, q_tilde_rate = q - q_d, qdot - q_d.diff(t)
    s = q_tilde_rate + lam * q_tilde
    qr_rate = q_d.diff(t) - lam * q_tilde
    qr_acceleration = q_d.diff(t, 2) - lam * q_tilde_rate
    Y = plant.regressor(qr_rate, qr_acceleration)
    point = {**dict(zip(signals.s, s)), **{signals.Y[j, i]: Y[j, i] for j in range(n) for i in range(Y.shape[1])}}
    commands = [sp.sympify(c).xreplace(point) for c in law.command]
    rates = {e: sp.sympify(r).xreplace(point) for e, r in law.estimates.items()}
    channels = [channel_symbols(j + 1) for j in range(n)]
    held = [sp.Symbol(f"v_{j + 1}", real=True) for j in range(n)]
    zones = [dead_zone(held[j], *channels[j]) for j in range(n)]
    u = sp.Matrix([zones[j].xreplace({held[j]: commands[j]}) for j in range(n)])
    mass, coriolis, gravity = (m.xreplace(physical) for m in (plant.mass, plant.coriolis, plant.gravity))
    det = mass.det()
    acceleration = mass.adjugate() * (u - coriolis * qdot - gravity) / det
    dead_values = {}
    for j, zone in enumerate(dead_zones):
        dead_values.update(dict(zip(channels[j], (zone.b_r, zone.b_l, zone.m_r, zone.m_l))))
    slopes = [channels[j][2] for j in range(n)]
    V = _candidate(plant, signals, estimates, list(s), slopes, physical)
    outputs = {}
    for j in range(n):
        outputs.update({f"q_tilde_{j + 1}": q_tilde[j], f"q_d_{j + 1}": q_d[j], f"s_{j + 1}": s[j],
                        f"v_{j + 1}": commands[j], f"u_{j + 1}": u[j]})
    outputs["V"] = V
    outputs.update(extra_outputs or {})
    states = (*plant.q, *plant.qdot, *law.estimates)
    constants = tuple(plant.true_values)
    parameters = (*design_values, *constants, *[p for group in channels for p in group])
    realization = {**dict(zip(signals.s, s)), **{signals.Y[j, i]: Y[j, i] for j in range(n) for i in range(Y.shape[1])},
                   **dict(zip(signals.reference_rate, qr_rate)),
                   **{signals.d[j]: u[j] - slopes[j] * commands[j] for j in range(n)},
                   **dict(zip(signals.m, slopes)), **physical}
    return ClosedLoop(
        name=name or law.name, time=t, states=states,
        rhs=(*qdot, *acceleration, *rates.values()), parameters=parameters,
        defaults={**design_values, **plant.true_values, **dead_values},
        initial_state=(*map(float, initial_state), *(float(estimates[e].start) for e in law.estimates)),
        outputs=outputs,
        laws={"controller": {f"v_{j + 1}": commands[j] for j in range(n)},
              "adaptation": {str(e): r for e, r in rates.items()}},
        command=tuple(held), dead_zone=tuple(zones),
        switching={f"v_{j + 1}": commands[j] for j in range(n)},
        realization=realization, dead_zone_parameters=tuple(channels),
    )


def _design_facts(plant: EulerLagrangePlant, bounds: tuple) -> list:
    """The plant's facts and, per input channel, the side lemma ``|d_j(v)| <= rho_j`` over its bounds."""
    facts = [ConditionResult(fact.name, HOLDS if fact.holds else VIOLATED, fact.statement, {},
                             f"checked symbolically for the declared M and C ({fact.source})" if fact.holds
                             else f"{fact.residual} is not identically zero")
             for fact in plant.facts()]
    for j, channel in enumerate(bounds, start=1):
        lemma = prove_disturbance_bound(channel)
        largest = max(branch.largest_abs for branch in lemma.branches)
        facts.append(ConditionResult(
            f"disturbance bound {j}", HOLDS if lemma.holds else VIOLATED,
            f"|d_{j}(v)| <= rho_{j} = {lemma.rho:.4g} for every v and every dead zone in channel {j}'s bounds",
            {f"rho_{j}": lemma.rho, f"max |d_{j}|": largest},
            "piece by piece, at the vertices of the bound box (d is multilinear there)"))
    return facts


def manipulator_case(*, name: str, title: str, source: str, plant: EulerLagrangePlant, command: tuple,
                     estimates: dict, reference: tuple, filter_pole, design_values: dict, dead_zones: tuple,
                     bounds: tuple, initial_state: tuple, hypotheses=(), claims=(), findings=(),
                     extra_outputs=None, **case_fields) -> Case:
    """A :class:`~dzsym.derive.case.Case` of a law on ``plant``: derivation, loop and ``rebuild`` from one law.

    The law is ``command`` (one per joint, in :func:`manipulator_signals`' symbols) and ``estimates``
    (``{estimate: Estimate(rate, gain=..., start=..., of=theta_i or 1/m_j)}``), its design values
    ``design_values`` (the loop's defaults).

    ``bounds`` holds one :class:`~dzsym.model.deadzone.DeadZoneBounds` per channel; the case's design
    checks are the plant's facts (symmetric ``M``, skew-symmetric ``M' - 2C``) and, by
    :meth:`~dzsym.derive.case.Case.design_check`, each hypothesis at the design values. Further
    :class:`~dzsym.derive.case.Case` fields (``state_box``, ``horizons``, ``properties``,
    ``dissipation``, ``hypothesis_values`` ...) pass through; ``findings`` are extra derivations.
    """
    def build(edited: AdaptiveLaw) -> Case:
        derivation = manipulator_derivation(plant, edited, estimates=estimates, hypotheses=hypotheses, claims=claims,
                                            name=name, title=title)
        loop = manipulator_loop(plant, edited, estimates=estimates, reference=reference, filter_pole=filter_pole,
                                design_values=design_values, dead_zones=dead_zones, initial_state=initial_state,
                                extra_outputs=extra_outputs, name=name)
        return Case(name=name, title=title, source=source, derivations=(derivation, *findings), loop=loop,
                    bounds=tuple(bounds), design_conditions=lambda: _design_facts(plant, bounds), law=edited,
                    rebuild=lambda other: replace(build(other), origin=case_fields.get("origin", "")),
                    **case_fields)

    bad = [str(k) for k, e in estimates.items() if not isinstance(e, Estimate) or e.gain is None or e.of is None]
    if bad:
        raise DerivationError(f"law {name!r}: estimates {bad} need Estimate(rate, gain=..., start=..., of=...)")
    return build(manipulator_law(name=name, title=title, source=source, command=command, estimates=estimates,
                                 design=tuple(design_values)))


def manipulator_law(*, name: str, title: str, source: str, command: tuple, estimates: dict, design: tuple) -> AdaptiveLaw:
    """The :class:`~dzsym.derive.closed_loop.AdaptiveLaw` of a manipulator: one command per joint, the update laws."""
    if not isinstance(command, tuple | list):
        raise DerivationError(f"law {name!r}: command={command!r} must be a tuple, one command per joint")
    return AdaptiveLaw(name=name, title=title, source=source, plant_class=MANIPULATOR,
                       command=tuple(sp.sympify(c) for c in command),
                       estimates={e: sp.sympify(x.rate) for e, x in estimates.items()}, design=tuple(design))
