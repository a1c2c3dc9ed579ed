"""A law in one call: :func:`declare` writes the :class:`~dzsym.derive.case.Case` a law file used to spell out.

A user states the plant (with its true values for simulation and the bounds of its unknowns), the
dead-zone bounds, the law (command, estimates with their update laws and gains), the claims and the
design values, each once. Everything else is derived, and any of it can be given instead:

- ``V``, the standard adaptive candidate from the estimates and their gains: class A paper 001 eq.
  (19) (one estimate per coefficient ``a_i``, then one of ``1/(b m)``), class B paper 000's (one of
  ``Phi``, one of each ``|Psi_i|``, further ones with ``of=``, the observer's weights ``P_j``);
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
``u_fd``, ``Y_i``, ``d``; class B ``s``, ``alpha``, ``r_i``, ``G``, ``B``, ``a_j``, ``Zhat_j``,
``d``), the unknown slope ``m`` (:data:`SLOPE`) and the known bounds ``m_min``, ``m_max`` and ``rho``
(:data:`KNOWN_BOUNDS`), class B's ``Phi``, ``Psi``, ``w`` and ``Ztilde`` (:func:`class_b_unknowns`),
the filter pole (the design value named ``lambda`` unless ``filter_pole`` says otherwise) and the
boundary layer (``epsilon``, or ``boundary_layer``). A law whose findings read it at other signals
(``derivations/jasim_t1.py``'s dense ``G`` and full ``B``) gives its pieces as functions of the
signals and the findings as :class:`Variant` records.
"""

from __future__ import annotations

import sys
from pathlib import Path

import sympy as sp

from dzsym.derive.case import Case
from dzsym.derive.declaration import (
    DEFAULT_HORIZONS,
    KNOWN_BOUNDS,
    SLOPE,
    ClassBUnknowns,
    Declaration,
    Estimate,
    Fields,
    Variant,
    class_b_unknowns,
    describe,
    signals_of,
)
from dzsym.derive.derived import Builder
from dzsym.errors import DerivationError
from dzsym.model.deadzone import DeadZone, DeadZoneBounds
from dzsym.model.examples import Example
from dzsym.model.plants import PlantA, PlantB

__all__ = ["DEFAULT_HORIZONS", "KNOWN_BOUNDS", "SLOPE", "ClassBUnknowns", "Declaration", "Estimate", "Variant",
           "class_b_unknowns", "declare", "describe", "signals_of"]


def _caller() -> str:
    """``file:line`` of the code that called :func:`declare` (the user's declaration)."""
    frame = sys._getframe(2)
    path = Path(frame.f_code.co_filename)
    try:  # as the user would name it, from the working directory
        path = path.resolve().relative_to(Path.cwd().resolve())
    except (ValueError, OSError):
        pass
    return f"{path}:{frame.f_lineno}"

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
    observer=None,
    design_values=None,
    claims=None,
    hypotheses=(),
    claim_values=None,
    set_values=None,
    unknown_values=None,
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
    parameter_ranges=None,
    presets=None,
    preset=None,
    studies=None,
    state_spreads=None,
    estimate_box=None,
    benchmark=None,
    projection_source=None,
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
        the plant, in order, then the estimate of ``1/(b m)``; class B: the estimate of ``Phi = 1/m``,
        then one of each ``|Psi_i|``, then others with ``of=`` (and ``within=`` for projected ones).
    observer : dict, class B
        ``{Zhat_j: Estimate(rate, gain=P_j, start=...)}``: the observer, ``P_j`` its weight in ``V``.
        ``command``, ``estimates``, ``observer`` and ``hypotheses`` may each be a function of the
        signals (``lambda signals: ...``), so that a :class:`Variant` can read them at other signals.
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
    set_values : dict, class B
        ``{set symbol: number}``: the projection sets' edges (loop parameters after the design values).
    unknown_values : dict, class B
        ``{unknown: its value along the loop}`` for an unknown named by ``Estimate(of=...)`` (theorem
        2's ``beta``, in the loop's dead-zone parameters).
    filter_pole, boundary_layer : Symbol, optional
        The filter pole ``lambda`` and the boundary layer ``epsilon`` (default: the design values of
        those names; a law without a boundary layer has none).
    lyapunov : Expr or callable, optional
        ``V`` when it is not the standard candidate: class A an expression in the derivation's symbols
        (the slope ``m``), or ``lyapunov(slope)``; class B ``lyapunov(Phi, Psi, Z_tilde, unknowns)``.
    outputs : dict, optional
        Further named loop outputs in signal symbols (``{"v_h": v_h}``).
    findings : tuple of Derivation or Variant, optional
        Further derivations (findings, expected refutations) beside the one derived.
    state_box, tied_states, horizons, properties, dissipation, property_values, hypothesis_values, \
design_conditions, design_ranges, parameter_ranges, presets, preset, studies, state_spreads, estimate_box, benchmark, \
projection_source
        The :class:`~dzsym.derive.case.Case` fields, each derived when left out (see the module
        notes). ``studies`` may be a callable ``studies(derivation) -> tuple of Study``, called with
        the derived derivation; ``dissipation`` and ``property_values`` may be callables of the loop.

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
    fields = Fields(name, where, given)
    fields.need("title", 'title="what the law is",')
    fields.need("source", 'source="where it comes from (a paper, your notes)",')
    derived = {}
    example = _example(fields, name, source, example, derived)
    built = Builder(fields, example, derived)
    return built.case()


def _example(fields: Fields, name, source, example, derived) -> Example:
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
