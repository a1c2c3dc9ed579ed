"""The closed loop in the plant's own coordinates: what code generation and simulation consume.

A :class:`ClosedLoop` is built from an :class:`AdaptiveLaw` (written once in ``derivations/``)
and an example plant, by substituting each pointwise signal symbol (``s``, ``u_fd``, ``Y_i``,
``alpha``, ``r_i``, ``G``, ``B`` ...) with its definition in the states, the reference and time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import sympy as sp

from dzsym.errors import ModelError
from dzsym.model.deadzone import dead_zone
from dzsym.model.filtered_error import lambda_v_vector, lambda_vector, tuning_error

__all__ = ["AdaptiveLaw", "ClosedLoop", "InputChannel", "TrackingError", "tracking_error", "TrueDeadZone", "true_dead_zone",
           "tracking_outputs"]


@dataclass(frozen=True)
class AdaptiveLaw:
    """A control law written pointwise, in signal symbols.

    Parameters
    ----------
    name, title, source : str
    plant_class : str
        Which plant the law is for: ``"A"`` (paper 001) or ``"B"`` (paper 000) for the builders of
        those classes, or any other name (``"strict-feedback"``, ``"pendulum"``) for a law whose case
        builds its derivations and loop itself (``Case.rebuild``): ``dzsym mutate`` edits every law
        alike.
    command : Expr or tuple of Expr
        The dead-zone command ``v``; a multi-input plant's law gives one per input channel
        (``(v_1, v_2)`` for a two-joint arm), each through its own dead zone.
    estimates : dict
        ``{estimate: rate}``, the update laws (projection written as ``Piecewise``).
    estimate_sets : dict
        ``{estimate: (lower, upper)}`` for projected estimates (symbols of the design).
    observer : dict
        ``{Z_hat_j: rate}`` for class B.
    design : tuple of Symbol
        The design parameters the law uses.
    """

    name: str
    title: str
    source: str
    plant_class: str
    command: sp.Expr
    estimates: dict
    design: tuple
    estimate_sets: dict = field(default_factory=dict)
    observer: dict = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.plant_class, str) or not self.plant_class.strip():
            raise ModelError(f"plant_class={self.plant_class!r} must name the plant the law is for ('A', 'B', "
                             "or a name of your own)")
        if not isinstance(self.estimates, dict):
            raise ModelError(f"law {self.name!r}: estimates={self.estimates!r} must be a dict {{estimate: rate}}")


@dataclass(frozen=True)
class InputChannel:
    """One input of a closed loop: the command symbol, its dead zone ``u_j = D_j(v_j)`` and its parameters.

    Parameters
    ----------
    command : Symbol
        The dead zone's input symbol ``v_j``.
    dead_zone : Expr
        ``D_j(v_j)`` in ``command`` and the channel's dead-zone parameters.
    parameters : tuple of Symbol
        ``(b_r, b_l, m_r, m_l)`` of this channel among the loop's parameters, or ``()``.
    law : str
        The name of this channel's command in ``laws["controller"]`` (``"v"``, ``"v_1"``, ...).
    """

    command: sp.Symbol
    dead_zone: sp.Expr
    parameters: tuple = ()
    law: str = "v"

    @property
    def parameter_names(self) -> tuple:
        """``("b_r", "b_l", "m_r", "m_l")`` (or the channel's own, ``("b_r_2", ...)``)."""
        return tuple(str(p) for p in self.parameters)


@dataclass(frozen=True)
class ClosedLoop:
    """Plant + dead zone + controller + observer + adaptation, as sympy expressions.

    Argument order everywhere is ``(t, x, p)``: time, the state vector in ``states`` order and the
    parameter vector in ``parameters`` order.

    Parameters
    ----------
    name : str
    time : Symbol
    states : tuple of Symbol
        Plant states (measured, then true unmeasured), observer states, estimates.
    rhs : tuple of Expr
        ``d/dt states``.
    parameters : tuple of Symbol
        Design parameters, true plant parameters and the true dead zone.
    defaults : dict
        ``{parameter: value}`` from the example.
    initial_state : tuple of float
    outputs : dict
        ``{name: Expr}``, the named signals (``x_tilde_1``, ``s``, ``s_eps``, ``v``, ``u``, ``V`` ...).
    laws : dict
        ``{"controller" | "observer" | "adaptation": {name: Expr}}``: the law pieces by themselves.
    command : Symbol or tuple of Symbol
        The dead-zone input symbol used by ``dead_zone``; a tuple, one per input channel, for a
        multi-input plant (each channel's command is then ``laws["controller"]["v_j"]``, j from 1).
    dead_zone : Expr or tuple of Expr
        ``u = D(v)`` in ``command`` and the dead-zone parameters; a tuple, one per channel.
    projection : dict
        ``{state: (lower, upper)}`` in parameters: the sets projected estimates must never leave.
    switching : dict
        ``{name: Expr}``: the switching functions of the law's nonsmooth terms.
    realization : dict
        ``{derivation symbol: Expr}``: each symbol of the pointwise derivation (``s``, ``u_fd``,
        ``Y_i``, ``d``, ``m``, observer errors ...) as an expression of this loop, so that
        :func:`dzsym.derive.case.check_agreement` can check the derivation's rates are this loop's.
    dead_zone_parameters : tuple of Symbol, optional
        ``(b_r, b_l, m_r, m_l)`` among ``parameters``: values must keep ``b_l < 0 < b_r`` and
        positive slopes (:meth:`parameter_vector` refuses others); with several channels, one such
        tuple per channel.
    """

    name: str
    time: sp.Symbol
    states: tuple
    rhs: tuple
    parameters: tuple
    defaults: dict
    initial_state: tuple
    outputs: dict
    laws: dict
    command: sp.Symbol
    dead_zone: sp.Expr
    projection: dict = field(default_factory=dict)
    switching: dict = field(default_factory=dict)
    realization: dict = field(default_factory=dict)
    dead_zone_parameters: tuple = ()

    def __post_init__(self):
        if len(self.rhs) != len(self.states):
            raise ModelError(f"rhs has {len(self.rhs)} entries for {len(self.states)} states")
        if len(self.initial_state) != len(self.states):
            raise ModelError(f"initial_state has {len(self.initial_state)} entries for {len(self.states)} states")
        missing = [str(p) for p in self.parameters if p not in self.defaults]
        if missing:
            raise ModelError(f"closed loop {self.name!r}: no default value for parameter(s) {missing}")
        self._check_channels()
        allowed = set(self.states) | set(self.parameters) | {self.time}
        parts = [("rhs", e) for e in self.rhs] + list(self.outputs.items())
        parts += [(f"realization of {k}", v) for k, v in self.realization.items()]
        for label, expr in parts:
            stray = sp.sympify(expr).free_symbols - allowed
            if stray:
                raise ModelError(
                    f"closed loop {self.name!r}: {label} depends on {sorted(map(str, stray))}, "
                    "which are neither states, parameters nor time"
                )

    def _check_channels(self) -> None:
        commands = self.command if isinstance(self.command, tuple) else (self.command,)
        zones = self.dead_zone if isinstance(self.dead_zone, tuple) else (self.dead_zone,)
        if isinstance(self.command, tuple) != isinstance(self.dead_zone, tuple) or len(commands) != len(zones):
            raise ModelError(f"closed loop {self.name!r}: command={self.command!r} and dead_zone must both be one "
                             "expression or both a tuple with one entry per input channel")
        if isinstance(self.command, tuple):
            groups = self.dead_zone_parameters
            if groups and (len(groups) != len(commands) or not all(isinstance(g, tuple) and len(g) == 4 for g in groups)):
                raise ModelError(f"closed loop {self.name!r}: dead_zone_parameters={groups!r} must hold one "
                                 f"(b_r, b_l, m_r, m_l) per input channel ({len(commands)})")
            laws = [f"v_{j + 1}" for j in range(len(commands))]
            missing = [name for name in laws if name not in (self.laws.get("controller") or {})]
            if missing:
                raise ModelError(f"closed loop {self.name!r}: laws['controller'] has no {missing}: a loop with "
                                 f"{len(commands)} input channels names each channel's command v_1, v_2, ...")

    @cached_property
    def channels(self) -> tuple:
        """The loop's input channels (:class:`InputChannel`), one per dead-zone command.

        A single-input loop has one, named ``"v"``, over ``dead_zone_parameters``.
        """
        if not isinstance(self.command, tuple):
            return (InputChannel(self.command, self.dead_zone, tuple(self.dead_zone_parameters), "v"),)
        groups = self.dead_zone_parameters or ((),) * len(self.command)
        return tuple(InputChannel(c, z, tuple(g), f"v_{j + 1}")
                     for j, (c, z, g) in enumerate(zip(self.command, self.dead_zone, groups)))

    @property
    def multi_input(self) -> bool:
        """Whether the loop has more than one input channel."""
        return isinstance(self.command, tuple)

    @cached_property
    def state_names(self) -> tuple:
        """The states' names, in ``states`` order (read per draw: sympy's printer takes ~20 us a name)."""
        return tuple(str(s) for s in self.states)

    @cached_property
    def parameter_names(self) -> tuple:
        """The parameters' names, in ``parameters`` order."""
        return tuple(str(p) for p in self.parameters)

    def parameter_vector(self, overrides: dict | None = None) -> list:
        """Parameter values in ``parameters`` order; ``overrides`` maps names or symbols to values.

        Every value must be a finite number that keeps its symbol's sign assumption (``positive``,
        ``nonnegative``, ``negative``, ``nonpositive``) and, for the dead zone, ``b_l < 0 < b_r`` and
        positive slopes: a :class:`~dzsym.errors.ModelError` names the first that does not.
        """
        values = dict(self.defaults)
        by_name = dict(zip(self.parameter_names, self.parameters))
        for key, value in (overrides or {}).items():
            symbol = by_name.get(key, key) if isinstance(key, str) else key
            if symbol not in values:
                raise ModelError(f"closed loop {self.name!r} has no parameter {key!r}; it has {sorted(by_name)}")
            values[symbol] = value
        vector = []
        for p in self.parameters:
            try:
                number = float(values[p])
            except (TypeError, ValueError):
                raise ModelError(f"parameter {p}={values[p]!r} is not a number") from None
            vector.append(number)
        self._check_values(dict(zip(self.parameters, vector)))
        return vector

    def _check_values(self, values: dict) -> None:
        signs = (("positive", lambda v: v > 0, "> 0"), ("nonnegative", lambda v: v >= 0, ">= 0"),
                 ("negative", lambda v: v < 0, "< 0"), ("nonpositive", lambda v: v <= 0, "<= 0"))
        for symbol, value in values.items():
            if not math.isfinite(value):
                raise ModelError(f"parameter {symbol}={value!r} must be a finite number")
            for assumption, holds, text in signs:
                if getattr(symbol, f"is_{assumption}") and not holds(value):
                    raise ModelError(f"parameter {symbol}={value!r} must be {text} (it is declared {assumption})")
        for channel in self.channels:
            if not channel.parameters:
                continue
            b_r, b_l, m_r, m_l = channel.parameters
            for symbol, holds, what in ((b_r, lambda v: v > 0, "> 0 (the right break point)"),
                                        (b_l, lambda v: v < 0, "< 0 (the left break point)"),
                                        (m_r, lambda v: v > 0, "> 0 (the right slope)"),
                                        (m_l, lambda v: v > 0, "> 0 (the left slope)")):
                if not holds(values[symbol]):
                    raise ModelError(f"dead-zone parameter {symbol}={values[symbol]!r} must be {what}")

    def state_index(self, name: str) -> int:
        for index, state in enumerate(self.state_names):
            if state == name:
                return index
        raise ModelError(f"closed loop {self.name!r} has no state {name!r}")


@dataclass(frozen=True)
class TrackingError:
    """The tracking error of an n-th order plant in its states: ``x_tilde``, ``s`` and the feedforward.

    ``feedforward = x_d^(n) - Lambda_v^T x_tilde``: paper 001's ``u_fd``, and ``w (alpha + f0)`` in class B.
    """

    reference: tuple
    x_tilde: tuple
    s: sp.Expr
    feedforward: sp.Expr


def tracking_error(reference, t, states, lam) -> TrackingError:
    """``x_tilde = x - [x_d, ..., x_d^(n-1)]``, ``s = Lambda^T x_tilde`` and the feedforward (paper 001 eq. 8)."""
    n = len(states)
    ref = tuple(sp.diff(reference, t, k) for k in range(n + 1))
    x_tilde = tuple(states[k] - ref[k] for k in range(n))
    s = sum(c * e for c, e in zip(lambda_vector(n, lam), x_tilde))
    feedforward = ref[n] - sum(c * e for c, e in zip(lambda_v_vector(n, lam), x_tilde))
    return TrackingError(ref, x_tilde, s, feedforward)


@dataclass(frozen=True)
class TrueDeadZone:
    """The plant's actual dead zone ``D(v)`` as closed-loop parameters ``b_r, b_l, m_r, m_l``."""

    command: sp.Symbol
    expression: sp.Expr
    parameters: tuple
    values: dict

    def apply(self, command) -> sp.Expr:
        return self.expression.xreplace({self.command: command})


def true_dead_zone(example, parameters) -> TrueDeadZone:
    """The dead zone of ``example`` over the parameter symbols ``(b_r, b_l, m_r, m_l)``."""
    b_r, b_l, m_r, m_l = parameters
    v = sp.Symbol("v", real=True)
    values = {b_r: example.dead_zone.b_r, b_l: example.dead_zone.b_l,
              m_r: example.dead_zone.m_r, m_l: example.dead_zone.m_l}
    return TrueDeadZone(v, dead_zone(v, b_r, b_l, m_r, m_l), tuple(parameters), values)


def tracking_outputs(tracking: TrackingError, command, u, eps) -> dict:
    """The outputs every closed loop has: ``x_tilde_k``, ``x_d``, ``s``, ``s_eps`` (with a layer), ``v``, ``u``."""
    outputs = {f"x_tilde_{k + 1}": e for k, e in enumerate(tracking.x_tilde)}
    outputs["x_d"] = tracking.reference[0]
    outputs["s"] = tracking.s
    if eps is not None:
        outputs["s_eps"] = tuning_error(tracking.s, eps)
    outputs["v"] = command
    outputs["u"] = u
    return outputs
