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

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import casadi

from dzsym.codegen.build import CompilerNotFound, build_shared_library, compile_function
from dzsym.codegen.config import DEFAULT_CONFIG, CodegenConfig, c_basename, function_name
from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.derive.closed_loop import ClosedLoop
from dzsym.errors import CodegenError

__all__ = ["FUNCTION_KINDS", "LoopFunctions", "compiled_loop_functions", "function_name", "loop_functions"]

#: The Functions of a :class:`LoopFunctions`, in the order they are emitted to C.
FUNCTION_KINDS = ("controller", "observer", "adaptation", "dead_zone", "rhs", "outputs", "rk4_step")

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
    compile_from : LoopFunctions, optional
        The in-memory Functions these were compiled from: :meth:`trajectory` then compiles its
        trajectories to C too, with ``compile_config`` (its cache folder and flags).
    compile_config : CodegenConfig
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
    compile_from: LoopFunctions | None = field(default=None, repr=False, compare=False)
    compile_config: CodegenConfig = field(default=DEFAULT_CONFIG, repr=False, compare=False)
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
            rounding of time). Built as a tower of Functions that call the RK4 step (see
            :func:`_repeated`), not a Python loop, so its graph grows only with ``log(n_steps)``.
            For compiled Functions (:func:`compiled_loop_functions`) the whole trajectory is
            emitted as C, compiled (cached by the hash of its C) and loaded with ``casadi.external``,
            so the steps run in C with no call back into CasADi's virtual machine.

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
            if self.compile_from is not None:
                built, _ = compile_function(self.compile_from.trajectory(n_steps, decimation),
                                            config=self.compile_config)
            else:
                built = self._build_trajectory(n_steps, decimation)
            self._trajectories[key] = built
        return self._trajectories[key]

    def _build_trajectory(self, n_steps: int, decimation: int) -> casadi.Function:
        n_x, n_p = len(self.loop.states), len(self.loop.parameters)
        # The carried state z = [x; k]: the state and the number k of the step about to be taken (a
        # double, exact below 2**53). The data c = [t0; dt; p] is passed to every call by pointer,
        # never copied per step, and no n_steps-long array of step numbers exists.
        n_z, n_c = n_x + 1, n_p + 2
        # In-memory SX steps are inlined into one SX Function; an external (compiled) rk4_step is called.
        symbolic = casadi.SX if self.rk4_step.is_a("SXFunction") else casadi.MX
        z, c = symbolic.sym("z", n_z), symbolic.sym("c", n_c)
        x, k, t0, dt, p = z[:n_x], z[n_x], c[0], c[1], c[2:]
        # Step k starts at t0 + k dt, computed afresh at every step (no accumulated rounding of time).
        x_next = self.rk4_step(t0 + k * dt, x, p, dt)
        advance = casadi.Function("advance", [z, c], [casadi.vertcat(x_next, k + 1)], ["z", "c"], ["z_next"])
        block = _repeated("steps", advance, decimation)  # decimation steps, final z only
        zb, cb = casadi.MX.sym("z", n_z), casadi.MX.sym("c", n_c)
        zb_next = block(zb, cb)
        sample = casadi.Function("sample", [zb, cb], [zb_next, zb_next[:n_x]], ["z", "c"], ["z_next", "X"])
        n_blocks, remainder = divmod(n_steps, decimation)
        samples = _repeated("samples", sample, n_blocks)
        t0_in, dt_in = casadi.MX.sym("t0"), casadi.MX.sym("dt")
        x0_in, p_in = casadi.MX.sym("x0", n_x), casadi.MX.sym("p", n_p)
        data = casadi.vertcat(t0_in, dt_in, p_in)
        z_final, X = samples(casadi.vertcat(x0_in, 0), data)
        if remainder:
            z_final = _repeated("tail", advance, remainder)(z_final, data)
        name = function_name(self.loop.name, f"trajectory_{n_steps}_{decimation}")
        return casadi.Function(name, [t0_in, x0_in, p_in, dt_in], [z_final[:n_x], X], ["t0", "x0", "p", "dt"],
                               ["x_final", "X"])


#: Calls per level of the Function towers of :func:`_repeated`.
TOWER_BASE = 10


def _chain(name: str, pieces) -> casadi.Function:
    """``(z, c) -> (z_next, [X])``: the ``pieces`` (same signature) called one after the other on z.

    The second output, when the pieces have one, is the horizontal concatenation of theirs.
    """
    first = pieces[0]
    z, c = casadi.MX.sym("z", first.size_in(0)), casadi.MX.sym("c", first.size_in(1))
    z_next, columns = z, []
    for piece in pieces:
        out = piece(z_next, c)
        if first.n_out() > 1:
            z_next, X = out
            columns.append(X)
        else:
            z_next = out
    outputs, names = [z_next], ["z_next"]
    if first.n_out() > 1:
        outputs.append(casadi.horzcat(*columns))
        names.append("X")
    return casadi.Function(name, [z, c], outputs, ["z", "c"], names)


def _repeated(name: str, step: casadi.Function, count: int) -> casadi.Function:
    """``step`` (``(z, c) -> (z_next, [X])``) applied ``count`` times, as a tower of Functions.

    Level ``i`` calls level ``i - 1`` :data:`TOWER_BASE` times (level 0 is ``step``), and the
    result calls each level as often as the base-:data:`TOWER_BASE` digits of ``count`` say, so the
    graph (and the generated C) grows with ``log(count)``, not ``count``. Unlike ``fold`` and
    ``mapaccum``, which stack every intermediate state, a level returns only its final ``z``
    (and the samples ``X`` when ``step`` has them), and ``c`` is passed through by pointer.
    """
    if count == 1:
        return step
    levels = [step]
    while TOWER_BASE ** len(levels) <= count:
        levels.append(_chain(f"{name}_{TOWER_BASE ** len(levels)}", [levels[-1]] * TOWER_BASE))
    calls, remaining = [], count
    for i in reversed(range(len(levels))):
        digit, remaining = divmod(remaining, TOWER_BASE ** i)
        calls.extend([levels[i]] * digit)
    return calls[0] if len(calls) == 1 else _chain(f"{name}_{count}", calls)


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
    channels = loop.channels
    v = casadi.SX.sym("v") if len(channels) == 1 else casadi.SX.sym("v", len(channels))
    dt = casadi.SX.sym("dt")
    symbols = {loop.time: t}
    symbols.update({s: x[i] for i, s in enumerate(loop.states)})
    symbols.update({s: p[i] for i, s in enumerate(loop.parameters)})
    translator = CasadiTranslator(symbols)
    txp, txp_names = [t, x, p], ["t", "x", "p"]

    def named(kind, inputs, input_names, output, output_name):
        # casadi.cse merges structurally identical nodes built separately (the same value, computed once).
        return casadi.Function(function_name(loop.name, kind), inputs, [casadi.cse(output)], input_names,
                               [output_name])

    dz_translator = CasadiTranslator({**{c.command: v[j] for j, c in enumerate(channels)},
                                      **{s: p[i] for i, s in enumerate(loop.parameters)}})
    dead_zone = named("dead_zone", [v, p], ["v", "p"],
                      casadi.vertcat(*[dz_translator.translate(c.dead_zone) for c in channels]), "u")
    # The command once, the dead zone applied to it: D(v(t, x, p)) in the rhs and the outputs is
    # translated as dead_zone(v_sx, p) instead of repeating v in the Piecewise's condition and branches.
    # A multi-input loop has one command per channel (v_1, v_2, ...), in and out as vectors.
    commands = [loop.laws["controller"][c.law] for c in channels]
    command_sx = casadi.vertcat(*[translator.translate(command) for command in commands])
    applied = dead_zone(command_sx, p)
    for j, (channel, command) in enumerate(zip(channels, commands)):
        translator.bind(channel.dead_zone.xreplace({channel.command: command}), applied if len(channels) == 1 else applied[j])

    xdot = casadi.vertcat(*[translator.translate(e) for e in loop.rhs])
    rhs = named("rhs", txp, txp_names, xdot, "xdot")
    y = casadi.vertcat(*[translator.translate(e) for e in loop.outputs.values()])
    outputs = named("outputs", txp, txp_names, y, "y")
    controller = named("controller", txp, txp_names, command_sx, "v")
    zhat_dot = _law_vector(loop, translator, "observer")
    observer = None if zhat_dot is None else named("observer", txp, txp_names, zhat_dot, "zhat_dot")
    adaptation = named("adaptation", txp, txp_names, _law_vector(loop, translator, "adaptation"), "estimates_dot")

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
        With ``casadi.external`` Functions, whose :meth:`~LoopFunctions.trajectory` is compiled C
        as well; the in-memory ones, with a warning, when no C compiler is found.

    Raises
    ------
    CodegenError
        If the compiler fails (its stderr is in the message).
    """
    config = DEFAULT_CONFIG if directory is None else CodegenConfig(cache_directory=Path(directory))
    in_memory = loop_functions(loop)
    try:
        library = build_shared_library(list(in_memory.functions().values()), c_basename(loop.name), config=config)
    except CompilerNotFound as missing:
        warnings.warn(f"{missing}; evaluating {loop.name!r} in memory instead of compiled C",
                      RuntimeWarning, stacklevel=2)
        return in_memory
    loaded = {kind: casadi.external(f.name(), str(library)) for kind, f in in_memory.functions().items()}
    return LoopFunctions(
        loop=loop, rhs=loaded["rhs"], outputs=loaded["outputs"], output_names=in_memory.output_names,
        controller=loaded["controller"], observer=loaded.get("observer"), adaptation=loaded["adaptation"],
        dead_zone=loaded["dead_zone"], rk4_step=loaded["rk4_step"], compile_from=in_memory,
        compile_config=config,
    )
