"""What the controller of a closed loop sees and keeps: the plant's measured states, its own states, its design values.

A closed loop's state is the plant's (measured, then unmeasured), the observer's and the estimates'
(:class:`~dzsym.derive.closed_loop.ClosedLoop`); its parameters are design values, the true plant
and the true dead zone. A controller on its target holds only its own states and reads only what its
laws read: the measured states and the design values (the projection's edges among them). Both are
read off the laws' expressions, never off a name.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.errors import ModelError

__all__ = ["ControllerInterface", "controller_interface", "held_command_swap"]


@dataclass(frozen=True)
class ControllerInterface:
    """The split of a loop's states and parameters between the plant and the controller.

    Parameters
    ----------
    plant : tuple of int
        Indices (in ``loop.states``) of the plant's states.
    controller : tuple of int
        Indices of the controller's states: the observer's, then the estimates', in the order of the
        rates of the ``observer`` and ``adaptation`` Functions.
    measured : tuple of int
        Indices of the plant states the controller's laws read.
    parameters : tuple of int
        Indices (in ``loop.parameters``) of those the laws and the projection's edges read.
    """

    plant: tuple
    controller: tuple
    measured: tuple
    parameters: tuple

    def names(self, loop) -> dict:
        """``{"measured": [...], "controller": [...], "parameters": [...]}`` by name."""
        return {"measured": [str(loop.states[i]) for i in self.measured],
                "controller": [str(loop.states[i]) for i in self.controller],
                "parameters": [str(loop.parameters[i]) for i in self.parameters]}


def controller_interface(loop) -> ControllerInterface:
    """The :class:`ControllerInterface` of ``loop``.

    Raises
    ------
    ModelError
        When a law names a state the loop does not have.
    """
    names = [str(s) for s in loop.states]
    own = [str(n) for part in ("observer", "adaptation") for n in (loop.laws.get(part) or {})]
    missing = [n for n in own if n not in names]
    if missing:
        raise ModelError(f"closed loop {loop.name!r}: the laws name {missing}, which are not states")
    controller = tuple(names.index(n) for n in own)
    plant = tuple(i for i in range(len(names)) if i not in controller)
    laws = [sp.sympify(e) for part in ("controller", "observer", "adaptation") for e in (loop.laws.get(part) or {}).values()]
    edges = [sp.sympify(b) for bounds in loop.projection.values() for b in bounds]
    read = set().union(*(e.free_symbols for e in laws + edges))
    measured = tuple(i for i in plant if loop.states[i] in read)
    parameters = tuple(i for i, p in enumerate(loop.parameters) if p in read)
    return ControllerInterface(plant, controller, measured, parameters)


def held_command_swap(loop, held) -> dict:
    """``{D(v(x)): D(held), v(x): held}``: the loop's expressions with the command a symbol of its own.

    On a target the command is what the controller computed at the last sample and holds; an
    expression of the loop (a plant rate, an output such as ``d/m``) reads it through the law's
    command ``v(t, x, p)`` and the dead zone applied to it, both replaced by ``held``.
    """
    command = loop.laws["controller"]["v"]
    return {loop.dead_zone.xreplace({loop.command: command}): loop.dead_zone.xreplace({loop.command: held}),
            command: held}
