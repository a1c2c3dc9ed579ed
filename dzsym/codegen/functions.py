"""Named CasADi Functions for one closed loop: controller, observer, adaptation, dead zone, rhs, RK4.

Every Function takes ``(t, x, p)`` (time, the state in ``loop.states`` order, the parameters in
``loop.parameters`` order), except ``dead_zone`` (``(v, p)``) and ``rk4_step`` (``(t, x, p, dt)``),
and names its inputs and outputs. Function names are prefixed with the loop's name
(``wang2004_controller``), so several loops can be linked into one C program.

Notes
-----
The RK4 step is the classical one,
``x+ = x + dt/6 (k1 + 2 k2 + 2 k3 + k4)``, followed by the projection of each estimate of
``loop.projection`` onto its interval: ``x+_i = min(upper_i, max(lower_i, x+_i))``. The update
laws stop an estimate at its edge only in continuous time; the clip keeps one step's overshoot
from leaving the set.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field

import casadi

from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.derive.closed_loop import ClosedLoop
from dzsym.errors import CodegenError

__all__ = ["FUNCTION_KINDS", "LoopFunctions", "compiled_loop_functions", "function_name", "loop_functions"]

#: The Functions of a :class:`LoopFunctions`, in the order they are emitted to C.
FUNCTION_KINDS = ("controller", "observer", "adaptation", "dead_zone", "rhs", "outputs", "rk4_step")

_IDENTIFIER = re.compile(r"[^0-9A-Za-z_]")


def function_name(loop_name: str, kind: str) -> str:
    """The C identifier of a Function: ``<loop name>_<kind>``, non-identifier characters as ``_``."""
    name = _IDENTIFIER.sub("_", f"{loop_name}_{kind}")
    return f"f_{name}" if name[0].isdigit() else name


@dataclass(frozen=True)
class LoopFunctions:
    """The CasADi Functions of one :class:`~dzsym.derive.closed_loop.ClosedLoop`.

    Parameters
    ----------
    loop : ClosedLoop
    rhs : casadi.Function
        ``["t", "x", "p"] -> ["xdot"]``.
    outputs : casadi.Function
        ``["t", "x", "p"] -> ["y"]``, ``y`` the values of ``loop.outputs`` in dict order.
    output_names : tuple of str
        The names of ``y``'s entries.
    controller : casadi.Function
        ``["t", "x", "p"] -> ["v"]``, the dead-zone command.
    observer : casadi.Function or None
        ``["t", "x", "p"] -> ["zhat_dot"]`` (class B only).
    adaptation : casadi.Function
        ``["t", "x", "p"] -> ["estimates_dot"]``, the update laws (with their projection).
    dead_zone : casadi.Function
        ``["v", "p"] -> ["u"]``.
    rk4_step : casadi.Function
        ``["t", "x", "p", "dt"] -> ["x_next"]``, one RK4 step followed by the clip of each projected
        estimate onto ``[lower, upper]`` of ``loop.projection``.
    """

    loop: ClosedLoop
    rhs: casadi.Function
    outputs: casadi.Function
    output_names: tuple
    controller: casadi.Function
    observer: casadi.Function | None
    adaptation: casadi.Function
    dead_zone: casadi.Function
    rk4_step: casadi.Function
    _trajectories: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def functions(self) -> dict:
        """``{kind: Function}`` for the kinds of :data:`FUNCTION_KINDS` this loop has."""
        found = {kind: getattr(self, kind) for kind in FUNCTION_KINDS}
        return {kind: f for kind, f in found.items() if f is not None}

    def trajectory(self, n_steps: int, decimation: int = 1) -> casadi.Function:
        """``n_steps`` RK4 steps as one Function, keeping the state every ``decimation`` steps.

        Parameters
        ----------
        n_steps : int
            Number of RK4 steps, >= 1.
        decimation : int
            Keep every ``decimation``-th state, 1 <= decimation <= n_steps.

        Returns
        -------
        casadi.Function
            ``["t0", "x0", "p", "dt"] -> ["x_final", "X"]``; ``X`` is
            ``n_states x (n_steps // decimation)``, column ``j`` the state at
            ``t0 + (j + 1) decimation dt``. Step ``k`` starts at ``t0 + k dt`` (no accumulated
            rounding of time). Built with ``fold`` and ``mapaccum``, not a Python loop, so its
            graph does not grow with ``n_steps``.

        Raises
        ------
        CodegenError
            For ``n_steps`` or ``decimation`` that are not positive integers, or ``decimation > n_steps``.
        """
        for label, value in (("n_steps", n_steps), ("decimation", decimation)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise CodegenError(f"trajectory: {label}={value!r} must be an integer >= 1")
        if decimation > n_steps:
            raise CodegenError(f"trajectory: decimation={decimation} must be <= n_steps={n_steps}")
        key = (n_steps, decimation)
        if key not in self._trajectories:
            self._trajectories[key] = self._build_trajectory(n_steps, decimation)
        return self._trajectories[key]

    def _build_trajectory(self, n_steps: int, decimation: int) -> casadi.Function:
        n_x, n_p = len(self.loop.states), len(self.loop.parameters)
        x = casadi.MX.sym("x", n_x)
        k = casadi.MX.sym("k")
        t0, dt = casadi.MX.sym("t0"), casadi.MX.sym("dt")
        p = casadi.MX.sym("p", n_p)
        # One step, numbered k from t0: the time is t0 + k dt, computed afresh at every step.
        step = casadi.Function("step", [x, k, t0, p, dt], [self.rk4_step(t0 + k * dt, x, p, dt)],
                               ["x", "k", "t0", "p", "dt"], ["x_next"])
        block = step.fold(decimation)  # decimation steps, final state only
        offsets = casadi.DM(list(range(decimation))).T
        first = casadi.MX.sym("first")
        block_fn = casadi.Function("block", [x, first, t0, p, dt],
                                   [block(x, first + offsets, t0, p, dt)],
                                   ["x", "first", "t0", "p", "dt"], ["x_next"])
        n_blocks, remainder = divmod(n_steps, decimation)
        blocks = block_fn.mapaccum(n_blocks)
        firsts = casadi.DM([decimation * j for j in range(n_blocks)]).T
        X = blocks(x, firsts, t0, p, dt)
        x_final = X[:, -1]
        if remainder:
            tail = step.fold(remainder)
            x_final = tail(x_final, casadi.DM(list(range(n_blocks * decimation, n_steps))).T, t0, p, dt)
        name = function_name(self.loop.name, f"trajectory_{n_steps}_{decimation}")
        return casadi.Function(name, [t0, x, p, dt], [x_final, X], ["t0", "x0", "p", "dt"], ["x_final", "X"])


def _law_vector(loop: ClosedLoop, translator: CasadiTranslator, part: str):
    rates = loop.laws.get(part) or {}
    return casadi.vertcat(*[translator.translate(e) for e in rates.values()]) if rates else None


def loop_functions(loop: ClosedLoop) -> LoopFunctions:
    """The in-memory CasADi SX Functions of ``loop``.

    Parameters
    ----------
    loop : ClosedLoop

    Returns
    -------
    LoopFunctions

    Raises
    ------
    UnsupportedExpressionError
        If an expression of the loop holds a construct the translator cannot represent.
    CodegenError
        If the loop has no controller or adaptation law.
    """
    for part in ("controller", "adaptation"):
        if not loop.laws.get(part):
            raise CodegenError(f"closed loop {loop.name!r}: laws[{part!r}] is missing or empty")
    t = casadi.SX.sym("t")
    x = casadi.SX.sym("x", len(loop.states))
    p = casadi.SX.sym("p", len(loop.parameters))
    v = casadi.SX.sym("v")
    dt = casadi.SX.sym("dt")
    symbols = {loop.time: t}
    symbols.update({s: x[i] for i, s in enumerate(loop.states)})
    symbols.update({s: p[i] for i, s in enumerate(loop.parameters)})
    translator = CasadiTranslator(symbols)
    txp, txp_names = [t, x, p], ["t", "x", "p"]

    def named(kind, inputs, input_names, output, output_name):
        return casadi.Function(function_name(loop.name, kind), inputs, [output], input_names, [output_name])

    xdot = casadi.vertcat(*[translator.translate(e) for e in loop.rhs])
    rhs = named("rhs", txp, txp_names, xdot, "xdot")
    y = casadi.vertcat(*[translator.translate(e) for e in loop.outputs.values()])
    outputs = named("outputs", txp, txp_names, y, "y")
    controller = named("controller", txp, txp_names, translator.translate(loop.laws["controller"]["v"]), "v")
    zhat_dot = _law_vector(loop, translator, "observer")
    observer = None if zhat_dot is None else named("observer", txp, txp_names, zhat_dot, "zhat_dot")
    adaptation = named("adaptation", txp, txp_names, _law_vector(loop, translator, "adaptation"), "estimates_dot")
    dz_translator = CasadiTranslator({loop.command: v, **{s: p[i] for i, s in enumerate(loop.parameters)}})
    dead_zone = named("dead_zone", [v, p], ["v", "p"], dz_translator.translate(loop.dead_zone), "u")

    k1 = rhs(t, x, p)
    k2 = rhs(t + dt / 2, x + dt / 2 * k1, p)
    k3 = rhs(t + dt / 2, x + dt / 2 * k2, p)
    k4 = rhs(t + dt, x + dt * k3, p)
    x_next = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    entries = casadi.vertsplit(x_next)
    for state, (lower, upper) in loop.projection.items():
        i = loop.states.index(state)
        entries[i] = casadi.fmin(translator.translate(upper), casadi.fmax(translator.translate(lower), entries[i]))
    rk4_step = named("rk4_step", [t, x, p, dt], ["t", "x", "p", "dt"], casadi.vertcat(*entries), "x_next")

    return LoopFunctions(
        loop=loop, rhs=rhs, outputs=outputs, output_names=tuple(loop.outputs), controller=controller,
        observer=observer, adaptation=adaptation, dead_zone=dead_zone, rk4_step=rk4_step,
    )


def compiled_loop_functions(loop: ClosedLoop, *, directory=None) -> LoopFunctions:
    """The Functions of ``loop`` compiled to C (``-O3``) and loaded with ``casadi.external``.

    Parameters
    ----------
    loop : ClosedLoop
    directory : path-like, optional, keyword-only
        Where the C source and the shared library go; by default a per-user cache folder under
        the system's temporary directory, keyed by the hash of the C source (a library already
        built there is reused).

    Returns
    -------
    LoopFunctions
        With ``casadi.external`` Functions; the in-memory ones, with a warning, when no C compiler
        is found.

    Raises
    ------
    CodegenError
        If the compiler fails (its stderr is in the message).
    """
    from dzsym.codegen.build import CompilerNotFound, build_shared_library

    in_memory = loop_functions(loop)
    try:
        library = build_shared_library(in_memory, directory=directory)
    except CompilerNotFound as missing:
        warnings.warn(f"{missing}; evaluating {loop.name!r} in memory instead of compiled C",
                      RuntimeWarning, stacklevel=2)
        return in_memory
    loaded = {kind: casadi.external(f.name(), str(library)) for kind, f in in_memory.functions().items()}
    return LoopFunctions(
        loop=loop, rhs=loaded["rhs"], outputs=loaded["outputs"], output_names=in_memory.output_names,
        controller=loaded["controller"], observer=loaded.get("observer"), adaptation=loaded["adaptation"],
        dead_zone=loaded["dead_zone"], rk4_step=loaded["rk4_step"],
    )
