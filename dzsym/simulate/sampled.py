"""The closed loop as it runs on a target: the controller sampled at a period T, its command held.

The proofs are for continuous time. On a target the controller reads the measured plant state at
``t_k = t0 + k T``, computes the command ``v_k``, and a zero-order hold applies it until ``t_{k+1}``
(with ``delay=True``, ``v_k`` is applied one sample later, over ``[t_{k+1}, t_{k+2})``: the time the
computation takes). The controller's own states (the observer's and the estimates) are advanced at the
samples only, by forward Euler, ``xi_{k+1} = xi_k + T f(t_k, x_k)``, each projected estimate clipped
onto its set: what a controller that sees only the samples computes. Between samples the plant,
in double precision, is integrated with the held command by classical RK4 at ``substeps`` steps per
period; the held command makes the plant's right-hand side smooth between samples (the dead zone's
kinks are in ``v``, constant there), so RK4 keeps its fourth order.

As ``T -> 0`` the run tends to the continuous closed loop, with an error of order ``T`` (the hold and
Euler are first order). The controller can be the double-precision CasADi Functions or the
float32 C of :mod:`dzsym.codegen.single` (``precision="single"``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp

from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.functions import loop_functions
from dzsym.codegen.interface import controller_interface, held_command_swap
from dzsym.codegen.single import single_precision_functions
from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.errors import ModelError, SimulationError
from dzsym.simulate.integrate import DEFAULT_LIMIT, Trajectory, _initial_state, projection_bounds

__all__ = ["PRECISIONS", "SampledLoop", "sampled_loop", "simulate_sampled"]

#: The controller implementations :func:`simulate_sampled` runs.
PRECISIONS = ("double", "single")

_SAMPLED: dict = {}


@dataclass(frozen=True)
class SampledLoop:
    """A closed loop split into the plant and the controller, with the Functions a sampled run calls.

    Parameters
    ----------
    loop : ClosedLoop
    plant : tuple of int
        Indices (in ``loop.states``) of the plant's states, integrated between samples.
    controller : tuple of int
        Indices of the controller's states, the observer's then the estimates', in the order of the
        rates of the ``observer`` and ``adaptation`` Functions.
    measured : tuple of str
        The plant states the controller's laws read (the measured signals).
    parameters : tuple of str
        The parameters the controller's laws read (its design values).
    plant_step : casadi.Function
        ``(t, x, p, v, h) -> x_next``: one RK4 step of the plant rows with the command ``v`` held and
        the controller's states constant.
    outputs : casadi.Function
        ``(t, x, p, v) -> y``: the loop's outputs with the command (and ``D(v)``) the held one.
    """

    loop: object
    plant: tuple
    controller: tuple
    measured: tuple
    parameters: tuple
    plant_step: ca.Function
    outputs: ca.Function


def sampled_loop(loop) -> SampledLoop:
    """Split ``loop`` into plant and controller (cached per loop).

    Raises
    ------
    ModelError
        When a plant row depends on the controller's states other than through ``D(v)``, the loop
        cannot be sampled (its command is not the only link from controller to plant).
    """
    if loop.multi_input:
        raise ModelError(f"closed loop {loop.name!r} has {len(loop.channels)} input channels; a sampled run holds "
                         "one command (the deploy section and --sample-period take single-input laws)")
    key = id(loop)
    if key in _SAMPLED and _SAMPLED[key][0] is loop:
        return _SAMPLED[key][1]
    names = [str(s) for s in loop.states]
    interface = controller_interface(loop)
    plant, controller = interface.plant, interface.controller
    held = sp.Symbol(f"{loop.command}_held", real=True)
    swap = held_command_swap(loop, held)
    controller_symbols = {loop.states[i] for i in controller}
    plant_rows = []
    for i in plant:
        row = sp.sympify(loop.rhs[i]).xreplace(swap)
        stray = sorted(map(str, row.free_symbols & controller_symbols))
        if stray:
            raise ModelError(f"closed loop {loop.name!r}: the plant's rate of {names[i]} reads the controller's "
                             f"{stray} other than through the command D(v); it cannot be run sampled")
        plant_rows.append(row)
    measured = tuple(interface.names(loop)["measured"])
    parameters = tuple(interface.names(loop)["parameters"])

    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", len(names)), ca.SX.sym("p", len(loop.parameters))
    v, h = ca.SX.sym("v"), ca.SX.sym("h")
    symbols = {loop.time: t, held: v, **{s: x[i] for i, s in enumerate(loop.states)},
               **{s: p[i] for i, s in enumerate(loop.parameters)}}
    translator = CasadiTranslator(symbols)
    rows = ca.vertcat(*[translator.translate(r) for r in plant_rows])
    f = ca.Function("plant_rhs", [t, x, p, v], [rows])

    def with_plant(state, rates):
        entries = ca.vertsplit(state)
        for j, i in enumerate(plant):
            entries[i] = entries[i] + rates[j]
        return ca.vertcat(*entries)

    k1 = f(t, x, p, v)
    k2 = f(t + h / 2, with_plant(x, h / 2 * k1), p, v)
    k3 = f(t + h / 2, with_plant(x, h / 2 * k2), p, v)
    k4 = f(t + h, with_plant(x, h * k3), p, v)
    x_next = with_plant(x, h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    plant_step = ca.Function(f"{loop.name}_plant_step", [t, x, p, v, h], [x_next], ["t", "x", "p", "v", "h"],
                             ["x_next"])
    y = ca.vertcat(*[translator.translate(sp.sympify(e).xreplace(swap)) for e in loop.outputs.values()])
    outputs = ca.Function(f"{loop.name}_sampled_outputs", [t, x, p, v], [y], ["t", "x", "p", "v"], ["y"])
    built = SampledLoop(loop, plant, controller, measured, parameters, plant_step, outputs)
    _SAMPLED[key] = (loop, built)
    return built


def _buffered(function, inputs, outputs):
    """``function`` bound to fixed float64 arrays (``Function.buffer``): each call reads ``inputs``, writes ``outputs``."""
    buffer, run = function.buffer()
    for i, array in enumerate(inputs):
        buffer.set_arg(i, memoryview(array))
    for i, array in enumerate(outputs):
        buffer.set_res(i, memoryview(array))

    def call():
        run()
        if buffer.ret() != 0:
            raise SimulationError(f"{function.name()} failed (return code {buffer.ret()})")
    return call


class _Controller:
    """The controller's command and rates at one sample, in double (CasADi) or single (float32 C) precision.

    ``t``, ``x`` and ``p`` are the arrays every call reads (float32 copies for the float32 C, so the
    inputs are rounded as a float32 target's would be); :meth:`sample` returns ``(v, rates)``.
    """

    def __init__(self, loop, precision, p):
        if precision not in PRECISIONS:
            raise ModelError(f"precision={precision!r} must be one of {PRECISIONS}")
        kinds = ("controller", *(k for k in ("observer", "adaptation") if loop.laws.get(k)))
        dtype = np.float32 if precision == "single" else np.float64
        self.t, self.x = np.zeros(1, dtype), np.zeros(len(loop.states), dtype)
        self.p = np.ascontiguousarray(p, dtype=dtype)
        if precision == "single":
            functions = single_precision_functions(loop)
        else:
            functions = loop_functions(loop).functions()
        self.outputs, self.calls = [], []
        for kind in kinds:
            f = functions[kind]
            size = f.output_sizes[0] if precision == "single" else f.numel_out(0)
            out = np.zeros(size, dtype)
            self.outputs.append(out)
            self.calls.append(f.bound([self.t, self.x, self.p], [out]) if precision == "single"
                              else _buffered(f, [self.t, self.x, self.p], [out]))

    def sample(self, t, x):
        self.t[0] = t
        self.x[:] = x
        for call in self.calls:
            call()
        rates = np.concatenate(self.outputs[1:]).astype(np.float64) if len(self.outputs) > 1 else np.empty(0)
        return float(self.outputs[0][0]), rates


def simulate_sampled(loop, *, t_final: float, period: float, substeps: int = 1, parameters: Mapping | None = None,
                     initial_state=None, delay: bool = False, precision: str = "double", t0: float = 0.0,
                     limits: Mapping | None = None, default_limit: float = DEFAULT_LIMIT) -> Trajectory:
    """Run ``loop`` with its controller sampled every ``period`` seconds and its command held.

    Parameters
    ----------
    loop : ClosedLoop
    t_final : float
        Seconds simulated; a whole number of periods (``t_final / period`` rounded, within 1e-9).
    period : float
        The sample period ``T`` (> 0).
    substeps : int
        RK4 steps of the plant per period (>= 1); every one is a sample of the returned run.
    parameters, initial_state : optional
        As for :func:`dzsym.simulate.integrate.simulate`.
    delay : bool
        Apply each command one sample late (the first period holds the command at ``t0``).
    precision : {"double", "single"}
        The controller's arithmetic: CasADi's double Functions, or the generated float32 C.
    limits, default_limit :
        The magnitude past which a state counts as blown up.

    Returns
    -------
    Trajectory
        Method ``"sampled"``: a sample at every substep (state, the held command ``v`` and every
        output), ``dt`` the substep; ``metadata["sampled"]`` holds the period, substeps, delay,
        precision, the measured states and the controller's parameters, and ``metadata["projection"]``
        the projected estimates' sets.

    Raises
    ------
    ModelError
        Bad arguments (one line naming the field).
    SimulationError
        A state that becomes NaN, infinite or larger than its limit, with the time.
    """
    for label, value in (("t_final", t_final), ("period", period)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ModelError(f"{label}={value!r} must be a finite number > 0")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ModelError(f"substeps={substeps!r} must be an integer >= 1")
    count = round(t_final / period)
    if count < 1 or abs(count * period - t_final) > 1e-9 * max(1.0, t_final):
        raise ModelError(f"t_final={t_final!r} must be a whole number of periods {period!r}")
    split = sampled_loop(loop)
    p = np.asarray(loop.parameter_vector(parameters), dtype=float)
    x = _initial_state(loop, initial_state).copy()
    names = [str(s) for s in loop.states]
    bounds = projection_bounds(loop, p)
    table = np.array([float((limits or {}).get(n, default_limit)) for n in names])
    for index, (lo, hi) in bounds.items():
        if not lo <= x[index] <= hi:
            raise ModelError(f"initial estimate {names[index]}(0)={float(x[index])!r} is outside its projection "
                             f"set [{lo!r}, {hi!r}]; start it inside (the theorems assume so)")
    controller_of = _Controller(loop, precision, p)
    controller = np.array(split.controller, dtype=int)
    h = period / substeps
    n_points = count * substeps + 1
    times = t0 + np.arange(n_points) * h
    X = np.empty((len(names), n_points))
    held = np.empty(n_points)
    # the plant's RK4 step on fixed arrays: the state advanced in place, substep after substep
    t_in, state, p_in = np.zeros(1), x.copy(), p.copy()
    v_in, h_in, state_next = np.zeros(1), np.array([h]), np.zeros(len(names))
    plant_step = _buffered(split.plant_step, [t_in, state, p_in, v_in, h_in], [state_next])
    pending = None
    for k in range(count):
        t_k = t0 + k * period
        fresh, rate = controller_of.sample(t_k, x)
        applied = fresh if not delay else (fresh if pending is None else pending)
        pending = fresh
        start = k * substeps
        X[:, start], held[start] = x, applied
        state[:] = x
        v_in[0] = applied
        for j in range(1, substeps + 1):
            t_in[0] = t_k + (j - 1) * h
            plant_step()
            state[:] = state_next
            if j < substeps:
                X[:, start + j], held[start + j] = state, applied
        x = state.copy()
        if controller.size:
            x[controller] = X[controller, start] + period * rate
            for index, (lo, hi) in bounds.items():
                x[index] = min(hi, max(lo, x[index]))
        bad = ~np.isfinite(x) | (np.abs(x) > table)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise SimulationError(f"closed loop {loop.name!r} sampled at T = {period:g} s: state {names[row]!r} = "
                                  f"{x[row]:.6g} left its bound {table[row]:.6g} at t = {t_k + period:.6g} s; "
                                  "shorten the period (--sample-period) or the horizon (--t-final)")
    t_end = t0 + count * period
    X[:, -1] = x
    fresh, _ = controller_of.sample(t_end, x)
    held[-1] = pending if delay and pending is not None else fresh
    mapped = split.outputs.map(n_points)
    (Y,) = evaluate(mapped, times[None, :], X, np.tile(p[:, None], (1, n_points)), held[None, :])
    signals = {n: X[i] for i, n in enumerate(names)}
    signals.update({name: np.asarray(Y[i]).ravel() for i, name in enumerate(loop.outputs)})
    if "v" not in loop.outputs:
        signals["v"] = held
    metadata = {"sampled": {"period": period, "substeps": substeps, "delay": delay, "precision": precision,
                            "measured": list(split.measured), "controller_parameters": list(split.parameters)},
                "projection": {names[i]: b for i, b in bounds.items()}}
    return Trajectory(loop.name, times, signals, dict(zip(map(str, loop.parameters), p)), h, "sampled",
                      tuple(names), tuple(loop.outputs), metadata)

