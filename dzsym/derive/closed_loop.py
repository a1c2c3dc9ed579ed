"""The closed loop in the plant's own coordinates: what code generation and simulation consume.

A :class:`ClosedLoop` is built from an :class:`AdaptiveLaw` (written once in ``derivations/``)
and an example plant, by substituting each pointwise signal symbol (``s``, ``u_fd``, ``Y_i``,
``alpha``, ``r_i``, ``G``, ``B`` ...) with its definition in the states, the reference and time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from dzsym.errors import ModelError

__all__ = ["AdaptiveLaw", "ClosedLoop"]


@dataclass(frozen=True)
class AdaptiveLaw:
    """A control law written pointwise, in signal symbols.

    Parameters
    ----------
    name, title, source : str
    plant_class : str
        ``"A"`` (paper 001) or ``"B"`` (paper 000).
    command : Expr
        The dead-zone command ``v``.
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
        if self.plant_class not in ("A", "B"):
            raise ModelError(f"plant_class={self.plant_class!r} must be 'A' or 'B'")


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
    command : Symbol
        The dead-zone input symbol used by ``dead_zone``.
    dead_zone : Expr
        ``u = D(v)`` in ``command`` and the dead-zone parameters.
    projection : dict
        ``{state: (lower, upper)}`` in parameters: the sets projected estimates must never leave.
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

    def __post_init__(self):
        if len(self.rhs) != len(self.states):
            raise ModelError(f"rhs has {len(self.rhs)} entries for {len(self.states)} states")
        if len(self.initial_state) != len(self.states):
            raise ModelError(f"initial_state has {len(self.initial_state)} entries for {len(self.states)} states")
        missing = [str(p) for p in self.parameters if p not in self.defaults]
        if missing:
            raise ModelError(f"closed loop {self.name!r}: no default value for parameter(s) {missing}")
        allowed = set(self.states) | set(self.parameters) | {self.time}
        for label, expr in [("rhs", e) for e in self.rhs] + list(self.outputs.items()):
            stray = sp.sympify(expr).free_symbols - allowed
            if stray:
                raise ModelError(
                    f"closed loop {self.name!r}: {label} depends on {sorted(map(str, stray))}, "
                    "which are neither states, parameters nor time"
                )

    def parameter_vector(self, overrides: dict | None = None) -> list:
        """Parameter values in ``parameters`` order; ``overrides`` maps names or symbols to values."""
        values = dict(self.defaults)
        by_name = {str(p): p for p in self.parameters}
        for key, value in (overrides or {}).items():
            symbol = by_name.get(key, key) if isinstance(key, str) else key
            if symbol not in values:
                raise ModelError(f"closed loop {self.name!r} has no parameter {key!r}; it has {sorted(by_name)}")
            values[symbol] = value
        return [float(values[p]) for p in self.parameters]

    def state_index(self, name: str) -> int:
        for index, state in enumerate(self.states):
            if str(state) == name:
                return index
        raise ModelError(f"closed loop {self.name!r} has no state {name!r}")
