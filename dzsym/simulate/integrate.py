"""Fixed-step RK4, compiled adaptive Dormand-Prince with switching events, and (for smooth laws
without projection) CVODES integration of a :class:`ClosedLoop`.

The integration runs through the CasADi functions of :mod:`dzsym.codegen.functions` (compiled C
by default): the generated ``trajectory`` function (the RK4 step, which clips projected estimates
to their sets after every step, repeated by a tower of Function calls; compiled to C as a whole
when ``compiled=True``) is called chunk by chunk, so memory stays bounded and a blow-up is caught
within one chunk of where it happens. Results come back through ``Function.buffer``
(:func:`dzsym.codegen.evaluate.evaluate`), written straight into NumPy arrays.

``method="adaptive"`` runs :mod:`dzsym.codegen.adaptive`: an embedded Dormand-Prince 5(4) pair
compiled with the generated right-hand side and the law's switching functions, which locates each
crossing of a switching surface and restarts the step there, slides (Filippov) on a surface both
sides push the solution onto, and clips every projected estimate onto its set; the whole run is
one call into C, the states written at the sample times from the dense output.

Notes
-----
Argument order is ``(t, x, p)`` everywhere, as in :class:`~dzsym.derive.closed_loop.ClosedLoop`.
After each chunk every state and every named output is checked: NaN, infinity, or a magnitude
above its limit stops the run with :class:`~dzsym.errors.SimulationError`, whose message names the
first offending signal and the time of the first sample where it went wrong.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from dzsym.codegen.adaptive import ADAPTIVE_CODES, Watch, compiled_adaptive
from dzsym.codegen.build import CompilerNotFound
from dzsym.codegen.config import CodegenConfig
from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.functions import compiled_loop_functions, loop_functions
from dzsym.errors import IntegratorStalled, ModelError, SimulationError
from dzsym.model.examples import MAX_STEPS
from dzsym.simulate.plots import run_png

__all__ = ["DEFAULT_LIMIT", "FEW_RUNS_FLAGS", "MAX_STEPS", "MEMORY_LIMIT", "METHODS", "RTOL_RANGE", "Trajectory", "adaptive_for", "at_states", "compile_for_few_runs",
           "functions_for",
           "simulate"]

#: The magnitude above which any state or output counts as a blow-up, unless ``limits`` says otherwise.
DEFAULT_LIMIT = 1e6
#: The relative tolerances the adaptive method takes: double precision cannot deliver less than 1e-14,
#: and a relative error of 1 or more is no accuracy at all.
RTOL_RANGE = (1e-14, 1.0)
#: The integration methods :func:`simulate` knows.
METHODS = ("rk4", "adaptive", "cvodes")
#: The bytes a run's kept samples may take unless told otherwise (states, outputs and time, float64).
MEMORY_LIMIT = 2.0 * 2**30
#: Steps per call of the generated trajectory function (rounded to a multiple of ``decimation``).
CHUNK_STEPS = 10_000

_FUNCTION_CACHE: dict = {}
_ADAPTIVE_CACHE: dict = {}
#: ``{id(loop): (loop, CodegenConfig)}``: loops whose adaptive library is built with another configuration
#: (:func:`compile_for_few_runs`).
_LOOP_CONFIG: dict = {}
#: The compiler flags of a loop that runs a few times only (a mutant): -O1 compiles a loop's adaptive
#: library in about 40% of -O3's time (jasim_t1: 1.7 s against 3.8 s) and runs it about 1.8 times slower
#: (10 ms against 6 ms for 12 s of theorem 1), which pays wherever a library serves fewer than ~300 runs.
FEW_RUNS_FLAGS = ("-O1", "-fPIC", "-shared")
_MAPPED_OUTPUTS: dict = {}


@dataclass(frozen=True)
class Trajectory:
    """A simulated closed-loop run: sample times and every state and output by name.

    Parameters
    ----------
    name : str
        The closed loop's name (``wang2004``, ``sato2005``, ``jasim_t1``, ``jasim_t2`` ...).
    t : ndarray, shape (N,)
        Sample times, ``t[0]`` the initial time.
    signals : dict of str to ndarray, shape (N,)
        Every state (``x_1``, ``thetahat_1``, ``Psihat_2`` ...) and every output of the loop
        (``x_tilde_1``, ``x_d``, ``s``, ``s_eps``, ``v``, ``u``, ``V`` ...).
    parameters : dict of str to float
        The parameter values the run used, by name.
    dt : float
        The integration step (RK4) or the output spacing (adaptive, CVODES).
    method : str
        ``"rk4"``, ``"adaptive"`` or ``"cvodes"``.
    state_names, output_names : tuple of str
        Which signals are states and which are outputs.

    Examples
    --------
    >>> from dzsym.load import load_case                        # doctest: +SKIP
    >>> run = simulate(load_case("wang2004").loop, t_final=2.0, dt=1e-3)  # doctest: +SKIP
    >>> float(abs(run["x_tilde_1"][-1])) < 0.05                 # doctest: +SKIP
    True
    """

    name: str
    t: np.ndarray
    signals: Mapping
    parameters: Mapping
    dt: float
    method: str = "rk4"
    state_names: tuple = ()
    output_names: tuple = ()
    metadata: Mapping = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"trajectory {self.name!r} has no signal {name!r}; it has {sorted(self.signals)}") from None

    def __contains__(self, name) -> bool:
        return name in self.signals

    @property
    def names(self) -> tuple:
        """All signal names, states first."""
        return tuple(self.signals)

    def states(self) -> np.ndarray:
        """The states as an array of shape ``(N, n_states)`` in the loop's state order."""
        return np.column_stack([self.signals[n] for n in self.state_names])

    def window(self, t_start: float, t_end: float | None = None) -> Trajectory:
        """The samples with ``t_start <= t <= t_end`` as a new :class:`Trajectory`."""
        t_end = self.t[-1] if t_end is None else t_end
        mask = (self.t >= t_start - 1e-12) & (self.t <= t_end + 1e-12)
        if not mask.any():
            raise ModelError(f"window [{t_start}, {t_end}] holds no sample of a run over [{self.t[0]}, {self.t[-1]}]")
        return Trajectory(self.name, self.t[mask], {k: v[mask] for k, v in self.signals.items()},
                          self.parameters, self.dt, self.method, self.state_names, self.output_names,
                          self.metadata)

    def envelope(self, name: str, t_start: float = 0.0, t_end: float | None = None) -> float:
        """``max |signal|`` over ``[t_start, t_end]``."""
        return float(np.max(np.abs(self.window(t_start, t_end)[name])))

    def _repr_png_(self) -> bytes:
        return run_png(self)


def functions_for(loop, *, compiled: bool = True, directory=None):
    """The (cached) :class:`~dzsym.codegen.functions.LoopFunctions` of ``loop``.

    The cache is keyed by the loop object itself (closed loops are immutable), so one compile
    serves every run of a property test.
    """
    key = (id(loop), bool(compiled))
    hit = _FUNCTION_CACHE.get(key)
    if hit is not None and hit[0] is loop:
        return hit[1]
    built = compiled_loop_functions(loop, directory=directory) if compiled else loop_functions(loop)
    _FUNCTION_CACHE[key] = (loop, built)
    return built


def compile_for_few_runs(loop, few: bool = True) -> None:
    """Build ``loop``'s adaptive libraries with :data:`FEW_RUNS_FLAGS` (``few=False``: the default flags again).

    For loops made for a handful of runs (the mutants of ``dzsym mutate``), where compiling costs more
    than the runs; the libraries land in the same cache, named by the hash of their C and flags.
    """
    if few:
        _LOOP_CONFIG[id(loop)] = (loop, CodegenConfig(compiler_flags=FEW_RUNS_FLAGS))
    else:
        _LOOP_CONFIG.pop(id(loop), None)


def _config_of(loop, directory):
    hit = _LOOP_CONFIG.get(id(loop))
    config = hit[1] if hit is not None and hit[0] is loop else None
    if directory is None:
        return {} if config is None else {"config": config}
    return {"config": replace(config or CodegenConfig(), cache_directory=directory)}


def adaptive_for(loop, *, directory=None, watch: Watch | None = None):
    """The (cached) compiled adaptive integrator of ``loop``, or ``None`` without a C compiler (warned).

    ``watch`` adds quadratures and a monitor (:class:`~dzsym.codegen.adaptive.Watch`; cached by the
    object, so keep one per loop). See :func:`dzsym.codegen.adaptive.compiled_adaptive`.
    """
    key = (id(loop), id(watch))
    hit = _ADAPTIVE_CACHE.get(key)
    if hit is not None and hit[0] is loop and hit[2] is watch:
        return hit[1]
    extra = {} if watch is None else {"quadratures": watch.quadratures, "monitor": watch.monitor,
                                      "switches": watch.switches}
    try:
        built = compiled_adaptive(loop, functions=functions_for(loop, compiled=False), **extra,
                                  **_config_of(loop, directory))
    except CompilerNotFound as missing:
        warnings.warn(f"{missing}; integrating {loop.name!r} with scipy's RK45 and the in-memory right-hand "
                      "side instead of the compiled adaptive integrator (no event location)", RuntimeWarning,
                      stacklevel=3)
        built = None
    _ADAPTIVE_CACHE[key] = (loop, built, watch)
    return built


def _as_float(field_name, value):
    if isinstance(value, bool):
        raise ModelError(f"{field_name}={value!r} must be a number")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{field_name}={value!r} must be a number") from None
    return number


def _initial_state(loop, initial_state) -> np.ndarray:
    names = list(loop.state_names)
    if initial_state is None:
        x0 = np.array(loop.initial_state, dtype=float)
    elif isinstance(initial_state, Mapping):
        x0 = np.array(loop.initial_state, dtype=float)
        for key, value in initial_state.items():
            x0[loop.state_index(str(key))] = _as_float(f"initial_state[{key!r}]", value)
    else:
        x0 = np.asarray(initial_state, dtype=float).ravel()
        if x0.shape != (len(names),):
            raise ModelError(f"initial_state has {x0.size} entries for the {len(names)} states {names} "
                             f"of closed loop {loop.name!r}")
    if not np.all(np.isfinite(x0)):
        raise ModelError(f"initial_state={x0.tolist()!r} must be finite")
    return x0


def projection_bounds(loop, parameter_values) -> dict:
    """``{state index: (lower, upper)}`` of the projected estimates, as numbers."""
    by_symbol = dict(zip(loop.parameters, parameter_values))
    bounds = {}
    for estimate, (lower, upper) in loop.projection.items():
        lo = float(lower.xreplace(by_symbol)) if hasattr(lower, "xreplace") else float(lower)
        hi = float(upper.xreplace(by_symbol)) if hasattr(upper, "xreplace") else float(upper)
        bounds[loop.state_index(str(estimate))] = (lo, hi)
    return bounds


def _check_initial_estimates(loop, x0, bounds):
    for index, (lo, hi) in bounds.items():
        if not lo <= x0[index] <= hi:
            name = str(loop.states[index])
            raise ModelError(f"initial estimate {name}(0)={float(x0[index])!r} is outside its projection set "
                             f"[{lo!r}, {hi!r}]; start it inside (the theorems assume so)")


def _limits(names, limits, default_limit):
    table = dict.fromkeys(names, float(default_limit))
    for key, value in (limits or {}).items():
        if key not in table:
            raise ModelError(f"limits names the signal {key!r}, which the closed loop does not have; "
                             f"it has {sorted(table)}")
        bound = _as_float(f"limits[{key!r}]", value)
        if not bound > 0:
            raise ModelError(f"limits[{key!r}]={value!r} must be > 0")
        table[key] = bound
    return table


def _remedy(signal: str, *, step: bool = True) -> str:
    """What a user can change after a blow-up of ``signal``: the options that change it, by their names."""
    reduce = "reduce the step (--dt), " if step else ""
    return (f"{reduce}shorten the horizon (--t-final), or widen its bound (--limit {signal}=VALUE; in a law file "
            f"Horizons(limits={{{signal!r}: VALUE}}))")


def _screen(times, block, names, table, loop_name):
    """Raise SimulationError at the first sample (earliest time) where a signal is bad."""
    bounds = np.array([table[n] for n in names])[:, None]
    bad = ~np.isfinite(block) | (np.abs(block) > bounds)
    if not bad.any():
        return
    column = int(np.argmax(bad.any(axis=0)))
    rows = np.flatnonzero(bad[:, column])
    row = int(rows[0])
    value = block[row, column]
    what = "is NaN" if np.isnan(value) else "is infinite" if np.isinf(value) else \
        f"= {value:.6g} exceeds its bound {table[names[row]]:.6g}"
    others = [names[r] for r in rows[1:4]]
    also = f" (also {', '.join(others)})" if others else ""
    raise SimulationError(f"closed loop {loop_name!r}: signal {names[row]!r} {what} at t = {times[column]:.6g} s"
                          f"{also}; {_remedy(names[row])}")


def _outputs_block(functions, times, X, p, mapped_cache=None):
    """Evaluate the outputs at the sample times: shape (n_outputs, N)."""
    count = X.shape[1]
    if mapped_cache is None:  # the module's cache, keyed by the outputs Function (kept alive beside it)
        hit = _MAPPED_OUTPUTS.get((id(functions.outputs), count))
        mapped = hit[1] if hit is not None and hit[0] is functions.outputs else None
        if mapped is None:
            if len(_MAPPED_OUTPUTS) > 64:
                _MAPPED_OUTPUTS.clear()
            mapped = functions.outputs.map(count)
            _MAPPED_OUTPUTS[(id(functions.outputs), count)] = (functions.outputs, mapped)
    else:
        mapped = mapped_cache.get(count)
        if mapped is None:
            mapped = functions.outputs.map(count)
            mapped_cache[count] = mapped
    (Y,) = evaluate(mapped, times, X, np.tile(np.asarray(p, dtype=float)[:, None], (1, count)))
    return Y


def at_states(loop, t, states, *, parameters: Mapping | None = None) -> Trajectory:
    """The loop's outputs at given points, not integrated: a :class:`Trajectory` of method ``"states"``.

    ``t`` has shape ``(N,)`` and ``states`` shape ``(n_states, N)`` in ``loop.states`` order; every
    output (``s``, ``s_eps``, ``V`` ...) is evaluated at each ``(t_k, x_k)``. What a pointwise claim is
    read on between the states a run visits (:func:`dzsym.testing.draws.state_points`).
    """
    t = np.asarray(t, dtype=float).ravel()
    X = np.asarray(states, dtype=float)
    if X.shape != (len(loop.states), t.size):
        raise ModelError(f"states have shape {X.shape}; closed loop {loop.name!r} needs ({len(loop.states)}, {t.size})")
    p = loop.parameter_vector(parameters)
    Y = _outputs_block(functions_for(loop, compiled=False), t[None, :], X, p) if t.size else \
        np.empty((len(loop.outputs), 0))
    signals = {str(s): X[i] for i, s in enumerate(loop.states)}
    signals.update({name: np.asarray(Y[i]).ravel() for i, name in enumerate(loop.outputs)})
    return Trajectory(loop.name, t, signals, dict(zip(map(str, loop.parameters), p)), 0.0, "states",
                      tuple(map(str, loop.states)), tuple(loop.outputs))


def simulate(loop, *, t_final: float, dt: float, parameters: Mapping | None = None,
             initial_state=None, t0: float = 0.0, decimation: int = 1, compiled: bool = True,
             limits: Mapping | None = None, default_limit: float = DEFAULT_LIMIT, method: str = "rk4",
             functions=None, tolerance: float = 1e-8, memory_limit: float | None = MEMORY_LIMIT,
             rtol: float = 1e-6, atol: float = 1e-8, events: bool = True, sample_times=None,
             adaptive_options: Mapping | None = None, watch: Watch | None = None) -> Trajectory:
    """Integrate ``loop`` from ``t0`` to ``t0 + t_final`` and return every state and output.

    Parameters
    ----------
    loop : ClosedLoop
        The closed loop (``derivations.wang2004.closed_loop()`` ...).
    t_final : float
        The simulated duration in seconds (> 0); it must be a whole number of steps ``dt``.
    dt : float
        The RK4 step (``"rk4"``) or the output spacing (``"adaptive"``, ``"cvodes"``), > 0.
    parameters : dict, optional
        Overrides of the loop's default parameters, ``{name: value}`` (``{"b_r": 0.6, "m_r": 1.25}``).
    initial_state : sequence or dict, optional
        The full initial state in ``loop.states`` order, or ``{state name: value}`` overrides.
        Projected estimates must start inside their sets.
    t0 : float
        The initial time.
    decimation : int
        Keep every ``decimation``-th step (>= 1).
    compiled : bool
        Use the compiled C functions (``True``) or CasADi's in-memory virtual machine.
    limits : dict, optional
        ``{signal name: bound}``: the run stops when ``|signal| > bound``.
    default_limit : float
        The bound for every signal ``limits`` does not name.
    method : {"rk4", "adaptive", "cvodes"}
        Fixed-step RK4 with exact projection; the compiled adaptive Dormand-Prince 5(4) with
        switching events and exact projection (:mod:`dzsym.codegen.adaptive`; ``rtol``, ``atol``);
        or CVODES (only for loops without projection, and meant for smooth laws such as law S;
        the dead zone's kinks still cost it small steps).
    functions : LoopFunctions, optional
        Functions to use instead of building (and caching) them for ``loop``.
    tolerance : float
        Relative and absolute tolerance for CVODES.
    rtol, atol : float
        The adaptive method's tolerances: each step's error estimate is kept below
        ``atol + rtol |x_i|`` (RMS over the states).
    events : bool
        Locate the switching surfaces (adaptive; otherwise its steps go across them under error
        control alone).
    sample_times : array_like, optional
        Adaptive only: the times (increasing, in ``(t0, t0 + t_final]``) at which to keep the
        states and outputs, instead of every ``decimation dt``; ``t0`` is always the first sample.
    adaptive_options : dict, optional
        Further options of :meth:`dzsym.codegen.adaptive.AdaptiveIntegrator.run` (``event_tol``,
        ``min_dwell``, ``chatter_count``, ``sliding``, ``h_max``, ``max_steps``).
    memory_limit : float or None
        Bytes the kept samples may take (:data:`MEMORY_LIMIT`); a run that would keep more is
        refused before it starts, saying how much it needs (``None``: no limit).
    watch : Watch, optional
        Adaptive only: quadratures integrated along (their values become signals of the run, named
        by the watch) and a monitor read at every accepted step (``metadata["monitor"]``: per label,
        the smallest ``g - f``, its time, ``f`` and ``g``); see :class:`~dzsym.codegen.adaptive.Watch`.

    Returns
    -------
    Trajectory

    Raises
    ------
    SimulationError
        NaN, infinity or a signal beyond its limit; the message names the signal and the time.
    ModelError
        A bad argument (named in the message), or an initial estimate outside its set.

    Notes
    -----
    RK4 steps ``x_{k+1} = x_k + dt (k1 + 2 k2 + 2 k3 + k4)/6`` are taken by the generated
    ``rk4_step``, which then clips each projected estimate to ``[lower, upper]``: with the
    rates of paper 000 eqs. (12)-(13) (zero at the upper edge), this is the exact projection of the
    continuous law, and an estimate never leaves its set.

    Examples
    --------
    >>> from dzsym.load import load_case                              # doctest: +SKIP
    >>> run = simulate(load_case("sato2005").loop, t_final=5.0, dt=1e-3,
    ...                parameters={"b_r": 0.6, "b_l": -0.7})          # doctest: +SKIP
    >>> run.envelope("x_tilde_1", 2.0)                                # doctest: +SKIP
    """
    if method not in METHODS:
        raise ModelError(f"method={method!r} must be one of {METHODS}")
    t_final = _as_float("t_final", t_final)
    dt = _as_float("dt", dt)
    t0 = _as_float("t0", t0)
    if not (math.isfinite(t_final) and t_final > 0):
        raise ModelError(f"t_final={t_final!r} must be a finite number > 0")
    if not (math.isfinite(dt) and dt > 0):
        raise ModelError(f"dt={dt!r} must be a finite number > 0")
    if isinstance(decimation, bool) or not isinstance(decimation, int | np.integer) or decimation < 1:
        raise ModelError(f"decimation={decimation!r} must be an integer >= 1")
    decimation = int(decimation)
    if t_final / dt > MAX_STEPS:
        raise ModelError(f"t_final={t_final!r} at dt={dt!r} is {t_final / dt:.3g} steps; at most {MAX_STEPS:.3g} "
                         "(2**53: beyond it a step's index is not exact in double precision)")
    n_steps = int(round(t_final / dt))
    if n_steps < 1 or abs(n_steps * dt - t_final) > 1e-9 * max(1.0, t_final):
        raise ModelError(f"t_final={t_final!r} is not a whole number of steps dt={dt!r}; "
                         f"use t_final = k * dt (k = {max(1, n_steps)} gives {max(1, n_steps) * dt!r})")
    if n_steps % decimation:
        raise ModelError(f"t_final/dt = {n_steps} steps is not a multiple of decimation={decimation}")
    kept = n_steps // decimation + 1 if sample_times is None else np.size(sample_times) + 1
    needed = 8.0 * kept * (len(loop.states) + len(loop.outputs) + 1)
    if memory_limit is not None and needed > memory_limit:
        raise ModelError(f"t_final={t_final!r} at dt={dt!r} keeps {kept} samples of "
                         f"{len(loop.states) + len(loop.outputs)} signals, about {needed / 2**30:.1f} GiB (limit "
                         f"{memory_limit / 2**30:.1f} GiB): raise dt or decimation, shorten t_final, or lift "
                         "the limit (memory_limit=None; --force on the command line)")

    p = loop.parameter_vector(parameters)
    x0 = _initial_state(loop, initial_state)
    bounds = projection_bounds(loop, p)
    _check_initial_estimates(loop, x0, bounds)
    if method == "adaptive":
        for label, value in (("rtol", rtol), ("atol", atol)):
            value = _as_float(label, value)
            if not (math.isfinite(value) and value > 0):
                raise ModelError(f"{label}={value!r} must be a finite number > 0")
        if rtol < RTOL_RANGE[0]:
            raise ModelError(f"rtol={rtol!r} is below what double precision can deliver; use rtol >= 1e-14")
        if rtol >= RTOL_RANGE[1]:
            raise ModelError(f"rtol={rtol!r} must be < 1: a relative error of 1 is no accuracy at all")
        if atol >= DEFAULT_LIMIT:
            raise ModelError(f"atol={atol!r} must be < {DEFAULT_LIMIT:g}, the magnitude that counts as a blow-up: "
                             "an error allowed that large controls nothing")
    if sample_times is not None:
        if method != "adaptive":
            raise ModelError("sample_times is for method='adaptive'; the fixed-step methods sample every decimation dt")
        grid = np.asarray(sample_times, dtype=float).ravel()
        if grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0) or grid[0] <= t0 \
                or grid[-1] > t0 + t_final * (1 + 1e-12):
            raise ModelError(f"sample_times must be increasing finite times in (t0, t0 + t_final] = ({t0!r}, "
                             f"{t0 + t_final!r}]")
    if watch is not None and method != "adaptive":
        raise ModelError("watch (quadratures and a monitor) is for method='adaptive'")
    if method == "cvodes" and bounds:
        raise ModelError(f"method='cvodes' cannot project the estimates of {loop.name!r} "
                         f"({[str(loop.states[i]) for i in bounds]}); use method='rk4'")

    if functions is None:  # the adaptive run is one call into its own library: its outputs, at the kept
        # samples only, are read by CasADi's virtual machine rather than a second compiled library
        functions = functions_for(loop, compiled=compiled and method == "rk4")
    state_names = loop.state_names
    output_names = tuple(functions.output_names)
    names = state_names + output_names
    table = _limits(names, limits, default_limit)

    y0 = _outputs_block(functions, np.array([t0]), x0[:, None], p)
    _screen(np.array([t0]), np.vstack([x0[:, None], y0]), names, table, loop.name)
    extra = {}
    if method == "rk4":
        times, X, Y = _rk4(functions, loop.name, x0, p, t0, dt, n_steps, decimation, names, table)
    elif method == "adaptive":
        grid = t0 + dt * decimation * np.arange(1, n_steps // decimation + 1) if sample_times is None else grid
        times, X, Y, extra = _adaptive(loop, functions, x0, p, t0, grid, bounds, names, table, rtol, atol, events,
                                       dict(adaptive_options or {}), compiled, watch)
    else:
        times, X, Y = _cvodes(functions, loop.name, x0, p, t0, dt, n_steps, decimation, names, table, tolerance)
    times = np.concatenate([[t0], times])
    X = np.hstack([np.concatenate([x0, np.zeros(X.shape[0] - x0.size)])[:, None], X])
    Y = np.hstack([y0, Y])
    signals = {name: X[i] for i, name in enumerate(state_names)}
    signals.update({name: Y[i] for i, name in enumerate(output_names)})
    signals.update({name: X[x0.size + i] for i, name in enumerate(extra.pop("quadrature_names", ()))})
    return Trajectory(
        name=loop.name, t=times, signals=signals,
        parameters=dict(zip(loop.parameter_names, p)),
        dt=dt, method=method, state_names=state_names, output_names=output_names,
        metadata={"projection": {state_names[i]: b for i, b in bounds.items()}, "decimation": decimation,
                  "compiled": bool(compiled and method == "rk4") or bool(extra.get("compiled")), **extra},
    )


def _rk4(functions, loop_name, x0, p, t0, dt, n_steps, decimation, names, table):
    chunk = max(decimation, (CHUNK_STEPS // decimation) * decimation)
    chunk = min(chunk, n_steps)
    callers, mapped_outputs = {}, {}
    times, states, outputs = [], [], []
    x, done = x0, 0
    while done < n_steps:
        steps = min(chunk, n_steps - done)
        if steps not in callers:
            callers[steps] = functions.trajectory(steps, decimation)
        t_start = t0 + done * dt
        x_final, X = evaluate(callers[steps], t_start, x, p, dt)
        samples = steps // decimation
        if X.shape[1] == samples + 1:  # the trajectory function also returned x0
            X = X[:, 1:]
        t_block = t_start + dt * decimation * np.arange(1, samples + 1)
        Y = _outputs_block(functions, t_block, X, p, mapped_outputs)
        _screen(t_block, np.vstack([X, Y]), names, table, loop_name)
        times.append(t_block)
        states.append(X)
        outputs.append(Y)
        x = x_final.ravel()
        done += steps
    return np.concatenate(times), np.hstack(states), np.hstack(outputs)


def _cvodes(functions, loop_name, x0, p, t0, dt, n_steps, decimation, names, table, tolerance):
    n_x, n_p = x0.size, len(p)
    x = ca.MX.sym("x", n_x)
    q = ca.MX.sym("p", n_p)
    t = ca.MX.sym("t")
    ode = functions.rhs(t, x, q)
    samples = n_steps // decimation
    grid = t0 + dt * decimation * np.arange(1, samples + 1)
    times, states, outputs = [], [], []
    x_now, t_now = x0, t0
    block = max(1, CHUNK_STEPS // decimation)
    for start in range(0, samples, block):
        t_block = grid[start:start + block]
        integrator = ca.integrator("cvodes_run", "cvodes", {"x": x, "p": q, "t": t, "ode": ode}, t_now, t_block,
                                   {"abstol": tolerance, "reltol": tolerance, "max_num_steps": 10**6})
        try:
            result = integrator(x0=x_now, p=p)
        except RuntimeError as error:
            raise SimulationError(f"closed loop {loop_name!r}: CVODES failed after t = {t_now:.6g} s: {error}") from None
        X = np.array(result["xf"], dtype=float)
        Y = _outputs_block(functions, t_block, X, p)
        _screen(t_block, np.vstack([X, Y]), names, table, loop_name)
        times.append(t_block)
        states.append(X)
        outputs.append(Y)
        x_now, t_now = X[:, -1], float(t_block[-1])
    return np.concatenate(times), np.hstack(states), np.hstack(outputs)


def _adaptive(loop, functions, x0, p, t0, grid, bounds, names, table, rtol, atol, events, options, compiled,
              watch=None):
    n_x = x0.size
    integrator = adaptive_for(loop, watch=watch) if compiled else None
    state_limits = np.array([table[n] for n in names[:n_x]])
    if integrator is None:
        if watch is not None:
            raise ModelError(f"closed loop {loop.name!r}: quadratures and a monitor need the compiled adaptive "
                             "integrator (a C compiler; compiled=True)")
        return _adaptive_fallback(loop, functions, x0, p, t0, grid, bounds, names, table, rtol, atol)
    result = integrator.run(x0, p, t0, grid, rtol=rtol, atol=atol, projection=bounds, limits=state_limits,
                            events=events, **options)
    X = result.X
    times = grid[:X.shape[1]]
    Y = _outputs_block(functions, times, X[:n_x], p) if X.shape[1] else np.empty((len(names) - n_x, 0))
    _screen(times, np.vstack([X[:n_x], Y]), names, table, loop.name)
    if result.code != 0:
        stats = result.stats
        t_bad = stats["t_reached"]
        index = stats["bad_state"]
        if index >= 0:
            signal = names[index]
            raise SimulationError(
                f"closed loop {loop.name!r}: signal {signal!r} is non-finite or exceeds its bound "
                f"{table[signal]:.6g} at t = {t_bad:.6g} s (adaptive integrator: {ADAPTIVE_CODES[result.code]}); "
                f"check the parameters, or {_remedy(signal, step=False)}")
        raise IntegratorStalled(f"closed loop {loop.name!r}: the adaptive integrator stopped at t = {t_bad:.6g} s: "
                              f"{ADAPTIVE_CODES.get(result.code, result.code)} (after {stats['accepted_steps']} "
                              f"steps); loosen rtol/atol, shorten t_final or use method='rk4'")
    extra = {"adaptive": {**result.stats, "crossings": result.events}, "rtol": rtol, "atol": atol,
             "events": bool(events), "compiled": True}
    if watch is not None:
        extra["quadrature_names"] = tuple(watch.quadrature_names)
        if result.monitor is not None:
            extra["monitor"] = {label: tuple(float(v) for v in row) for label, row in zip(watch.monitor_labels,
                                                                                       result.monitor)}
    return times, X, Y, extra


def _adaptive_fallback(loop, functions, x0, p, t0, grid, bounds, names, table, rtol, atol):
    """Without a C compiler: scipy's RK45 (the same Dormand-Prince pair) on the in-memory rhs, the
    estimates clipped onto their sets where the rhs is evaluated and at the samples (no event location)."""
    from scipy.integrate import solve_ivp  # deferred: scipy is 0.3 s of every dzsym command's start-up

    index = np.array(list(bounds), dtype=int)
    lower = np.array([b[0] for b in bounds.values()])
    upper = np.array([b[1] for b in bounds.values()])
    rhs = functions.rhs

    def clip(x):
        if index.size:
            x = x.copy()
            x[index] = np.clip(x[index], lower, upper)
        return x

    def f(t, x):
        return np.asarray(rhs(t, clip(x), p), dtype=float).ravel()

    solution = solve_ivp(f, (t0, float(grid[-1])), x0, method="RK45", t_eval=grid, rtol=rtol, atol=atol)
    X = np.column_stack([clip(c) for c in solution.y.T]) if solution.y.size else np.empty((x0.size, 0))
    times = grid[:X.shape[1]]
    Y = _outputs_block(functions, times, X, p) if X.shape[1] else np.empty((len(names) - x0.size, 0))
    _screen(times, np.vstack([X, Y]), names, table, loop.name)
    if solution.status != 0:
        raise SimulationError(f"closed loop {loop.name!r}: RK45 stopped at t = {solution.t[-1] if solution.t.size else t0:.6g}"
                              f" s: {solution.message}")
    return times, X, Y, {"adaptive": {"fallback": "scipy RK45", "rhs_calls": int(solution.nfev)}, "rtol": rtol,
                         "atol": atol, "events": False, "compiled": False}
