"""A compiled adaptive integrator for any closed loop: Dormand-Prince 5(4) with switching events.

The loop's generated right-hand side and its switching functions (:func:`switching_surfaces`)
are emitted as CasADi C and compiled together with a hand-written C driver
(``adaptive_driver.c``: the DOPRI5 pair, step-size control, dense output, event location by
bisection on the dense output with a restart at each crossing, a chattering guard and the clip of
each projected estimate onto its set). One call integrates a whole run and writes the states at
the requested sample times; nothing goes back to Python per step.

Notes
-----
Why this and not CVODES: measured with ``dzsym bench`` (``docs/BENCHMARKS.md``), CasADi's CVODES
pays its own per-step overhead and a call into the external or virtual-machine right-hand side per
evaluation, and it knows neither the projection nor the law's switches; the nonsmooth laws are not
stiff, so an explicit pair with events is the better fit.

Switching surfaces ``g(t, x, p) = 0`` are read off the right-hand side itself, so a user's law
needs to declare nothing: each relation of a ``Piecewise`` condition (``a < b``: ``a - b``), the
argument ``a`` of ``sat`` at ``a = +-1`` (``|s| = eps``), of ``sign`` (``s_eps = 0``), ``Abs`` and
``Heaviside``, ``a - b`` of ``Min``/``Max``, and both edges of each estimate of
``loop.projection``. Surfaces equal up to sign are listed once. The tuning error ``s_eps`` is
translated as the code generator does (exactly 0 inside the boundary layer).

Two additions let a caller read properties as the run goes, in memory independent of the horizon:
*quadratures* ``q(t, x, p)``, integrated as extra states after the loop's (so an integral such as
``int_0^t k_d s_eps^2`` comes with the integrator's own error control, not a trapezoid over the
samples), and a *monitor* ``(t, [x; int q], p) -> [f; g]``, evaluated at the end of every accepted
step, of which the driver keeps the smallest ``g_k - f_k`` with its time (:attr:`AdaptiveRun.monitor`).
"""

from __future__ import annotations

import ctypes
import hashlib
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi
import numpy as np
import sympy as sp

from dzsym.codegen.build import (
    CompilerNotFound,
    cache_folder,
    compile_shared_library,
    find_c_compiler,
    keep_copy,
    source_digest,
    verified,
    write_c,
)
from dzsym.codegen.config import DEFAULT_CONFIG, CodegenConfig, c_basename, function_name
from dzsym.codegen.functions import loop_functions
from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.derive.closed_loop import ClosedLoop
from dzsym.errors import CodegenError
from dzsym.model.filtered_error import sat

__all__ = ["ADAPTIVE_CODES", "AdaptiveIntegrator", "AdaptiveRun", "Watch", "compiled_adaptive", "event_function", "event_jacobian",
           "switching_surfaces"]

DRIVER = Path(__file__).with_name("adaptive_driver.c")

#: The driver's return codes.
ADAPTIVE_CODES = {0: "ok", 1: "step size too small", 2: "too many steps", 3: "state non-finite or beyond its limit",
                  4: "evaluation failed", 5: "out of memory"}

_STATS = ("accepted_steps", "rejected_steps", "rhs_calls", "events_located", "t_reached", "bad_state",
          "samples_written", "guards_started", "event_calls", "steps_retaken_to_an_event", "smallest_step",
          "largest_step", "sliding_phases", "time_sliding", "crossings_logged", "slide_surface", "hops_not_crossing")

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_LONG_P = ctypes.POINTER(ctypes.c_long)


def _relations(condition):
    if isinstance(condition, sp.core.relational.Relational):
        yield condition.lhs - condition.rhs
    elif isinstance(condition, sp.logic.boolalg.BooleanFunction):
        for argument in condition.args:
            yield from _relations(argument)


def switching_surfaces(loop: ClosedLoop, extra=()) -> tuple:
    """The switching functions of ``loop``'s right-hand side and projection, ``((label, g), ...)``.

    Parameters
    ----------
    loop : ClosedLoop
    extra : sequence of sympy.Expr
        Further expressions integrated along (quadratures) whose switches are located too.

    Returns
    -------
    tuple of (str, sympy.Expr)
        One entry per surface ``g(t, x, p) = 0`` (see the module's Notes), in a fixed order: the
        right-hand side's, state by state in traversal order, then the projection edges.
    """
    found, seen = [], set()

    def add(label, g):
        # ``label`` is a function: a surface's name is printed once, when it is new (a loop's right-hand
        # side meets the same sign or sat node many times, and sympy's printer is slow).
        g = sp.sympify(g)
        if g.is_number or g in seen or -g in seen:
            return
        seen.add(g)
        found.append((label(), g))

    for expr in (*loop.rhs, *extra):
        for node in sp.preorder_traversal(expr):
            if isinstance(node, sp.Piecewise):
                for _, condition in node.args:
                    for g in _relations(condition):
                        add(lambda g=g: f"Piecewise condition {sp.sstr(g)} = 0", g)
            elif isinstance(node, sat):
                a = node.args[0]
                add(lambda: f"sat: {sp.sstr(a)} = 1", a - 1)
                add(lambda: f"sat: {sp.sstr(a)} = -1", a + 1)
            elif isinstance(node, sp.sign | sp.Abs | sp.Heaviside):
                add(lambda: f"{type(node).__name__}: {sp.sstr(node.args[0])} = 0", node.args[0])
            elif isinstance(node, sp.Min | sp.Max):
                first, *rest = node.args
                for other in rest:
                    add(lambda: f"{type(node).__name__}: {sp.sstr(first - other)} = 0", first - other)
    for estimate, (lower, upper) in loop.projection.items():
        add(lambda: f"projection: {estimate} = {lower}", estimate - lower)
        add(lambda: f"projection: {estimate} = {upper}", upper - estimate)
    return tuple(found)


def event_function(loop: ClosedLoop, surfaces=None, *, n_states: int | None = None) -> casadi.Function:
    """``["t", "x", "p"] -> ["g"]``: the switching functions (:func:`switching_surfaces`) as one SX Function.

    ``n_states`` sizes ``x`` when quadrature states follow the loop's (they enter no surface).
    """
    surfaces = switching_surfaces(loop) if surfaces is None else surfaces
    t = casadi.SX.sym("t")
    x = casadi.SX.sym("x", len(loop.states) if n_states is None else n_states)
    p = casadi.SX.sym("p", len(loop.parameters))
    symbols = {loop.time: t}
    symbols.update({s: x[i] for i, s in enumerate(loop.states)})
    symbols.update({s: p[i] for i, s in enumerate(loop.parameters)})
    translator = CasadiTranslator(symbols)
    values = [translator.translate(g) for _, g in surfaces] or [casadi.SX(0.0)]
    return casadi.Function(function_name(loop.name, "events"), [t, x, p], [casadi.cse(casadi.vertcat(*values))],
                           ["t", "x", "p"], ["g"])


def event_jacobian(events: casadi.Function) -> casadi.Function:
    """``["t", "x", "p"] -> ["g", "g_x", "g_t"]``: the events, their Jacobian in x and their t-derivative (dense)."""
    t, x, p = (casadi.SX.sym(events.name_in(i), events.sparsity_in(i)) for i in range(3))
    g = events(t, x, p)
    g_x = casadi.densify(casadi.jacobian(g, x))
    g_t = casadi.densify(casadi.jacobian(g, t))
    return casadi.Function(events.name() + "_jacobian", [t, x, p], [g, casadi.cse(g_x), casadi.cse(g_t)],
                           ["t", "x", "p"], ["g", "g_x", "g_t"])


@dataclass(frozen=True, eq=False)
class Watch:
    """What to integrate and read along a run besides the loop's states (see the module's last paragraph).

    Parameters
    ----------
    quadratures : casadi.Function or None
        ``(t, x, p) -> q``: integrated as states after the loop's, named ``quadrature_names``.
    quadrature_names : tuple of str
    monitor : casadi.Function or None
        ``(t, [x; int q], p) -> [f_1..f_K, g_1..g_K]``, its pairs named ``monitor_labels``.
    monitor_labels : tuple of str
    switches : tuple of sympy.Expr
        The expressions behind both, whose switching surfaces are located with the loop's.
    """

    quadratures: object = None
    quadrature_names: tuple = ()
    monitor: object = None
    monitor_labels: tuple = ()
    switches: tuple = ()


@dataclass(frozen=True)
class AdaptiveRun:
    """What one call of the driver returns.

    Parameters
    ----------
    X : ndarray, shape (n_states, n_samples_written)
        The states at the sample times reached (all of them when ``code == 0``).
    code : int
        0, or a key of :data:`ADAPTIVE_CODES`.
    stats : dict
        Accepted and rejected steps, right-hand-side calls, events located, the time reached,
        the offending state's index (``bad_state``, -1 for none), samples written, guards started, the
        surface slid on when the run ended (``slide_surface``, -1 for none) and the hops across a surface
        that did not cross it (``hops_not_crossing``).
    events : tuple of (float, str)
        The first located crossings: the time just past each (within ``event_tol`` of it) and the
        surface's label.
    monitor : ndarray, shape (n_monitored, 4)
        With a monitor: per pair ``k``, the smallest ``g_k - f_k`` over the accepted steps (``-inf``
        where one was NaN or infinite; ``inf`` when no step was accepted), its time, ``f_k`` and ``g_k``
        there.
    """

    X: np.ndarray
    code: int
    stats: dict
    events: tuple = ()
    monitor: np.ndarray | None = None

    @property
    def message(self) -> str:
        return ADAPTIVE_CODES.get(self.code, f"code {self.code}")


@dataclass(frozen=True)
class AdaptiveIntegrator:
    """A compiled Dormand-Prince 5(4) driver around one loop's generated rhs and events.

    Parameters
    ----------
    loop : ClosedLoop
    library : Path
        The shared library (driver, rhs and events compiled together).
    surfaces : tuple of (str, sympy.Expr)
        The event functions, in the order of the generated ``g``.
    n_quadratures, n_monitored : int
        Quadrature states after the loop's, and monitored pairs ``(f_k, g_k)``.
    """

    loop: ClosedLoop
    library: Path
    surfaces: tuple
    _run: object
    n_quadratures: int = 0
    n_monitored: int = 0

    @property
    def event_labels(self) -> tuple:
        return tuple(label for label, _ in self.surfaces)

    def run(self, x0, p, t0: float, sample_times, *, rtol: float, atol: float, h_init: float = 0.0,
            h_max: float = np.inf, max_steps: int = 10_000_000, projection=None, limits=None,
            events: bool = True, event_tol: float | None = None, min_dwell: float | None = None,
            chatter_count: int = 8, sliding: bool = True, delta: float = 1e-8,
            log_size: int = 1000) -> AdaptiveRun:
        """Integrate from ``(t0, x0)`` through ``sample_times`` (increasing, >= t0).

        Parameters
        ----------
        x0, p : array_like
            ``x0`` holds the loop's states, then (optionally: zero when left out) the quadratures' values.
        t0 : float
        sample_times : array_like
            Where the state is written (dense output between steps).
        rtol, atol : float
            The error per step is kept below ``atol + rtol |x_i|`` in the RMS norm (Hairer's).
        h_init, h_max : float
            First step (0: chosen by the driver) and largest step.
        max_steps : int
        projection : dict, optional
            ``{state index: (lower, upper)}``: each estimate is clipped onto its set.
        limits : array_like, optional
            Per state: the run stops (code 3) when ``|x_i|`` exceeds it or is not finite.
        events : bool
            Locate the switching surfaces (otherwise the steps go across them under error control).
        event_tol : float, optional
            Width in time of the bracket of each crossing; ``1e-10 max(1, |t_end|)`` by default.
        min_dwell, chatter_count : float, int
            The chattering guard: more than ``chatter_count`` crossings of one surface within
            ``min_dwell`` seconds (``1e-3 (t_end - t0)`` by default) stop its location for ``min_dwell``.
        sliding : bool
            Slide (Filippov) on a surface that both sides push the solution onto.
        delta : float
            Where the two one-sided fields of a sliding surface are evaluated: at ``g = -delta, +delta``.
        log_size : int
            How many located crossings :attr:`AdaptiveRun.events` keeps (time, surface label).
        """
        n = len(self.loop.states) + self.n_quadratures
        x0 = np.ascontiguousarray(x0, dtype=float).ravel()
        if x0.size == len(self.loop.states) and self.n_quadratures:
            x0 = np.concatenate([x0, np.zeros(self.n_quadratures)])
        p = np.ascontiguousarray(p, dtype=float).ravel()
        times = np.ascontiguousarray(sample_times, dtype=float).ravel()
        if x0.shape != (n,) or p.shape != (len(self.loop.parameters),):
            raise CodegenError(f"adaptive {self.loop.name!r}: x0 has shape {x0.shape} and p {p.shape}; expected "
                               f"({n},) and ({len(self.loop.parameters)},)")
        if times.size == 0 or np.any(np.diff(times) < 0) or times[0] < t0:
            raise CodegenError("sample_times must be a non-empty increasing sequence of times >= t0")
        for label, value in (("rtol", rtol), ("atol", atol)):
            if not (np.isfinite(value) and value > 0):
                raise CodegenError(f"{label}={value!r} must be a finite number > 0")
        span = float(times[-1] - t0)
        event_tol = 1e-10 * max(1.0, abs(float(times[-1]))) if event_tol is None else float(event_tol)
        min_dwell = 1e-3 * max(span, 1e-12) if min_dwell is None else float(min_dwell)
        if not event_tol > 0:
            raise CodegenError(f"event_tol={event_tol!r} must be > 0")
        projection = projection or {}
        index = np.ascontiguousarray(list(projection), dtype=np.int64)
        lower = np.ascontiguousarray([b[0] for b in projection.values()], dtype=float)
        upper = np.ascontiguousarray([b[1] for b in projection.values()], dtype=float)
        limit = np.full(n, np.inf)
        if limits is not None:
            limit[:len(limits)] = np.asarray(limits, dtype=float)
        X = np.empty((times.size, n))
        stats = np.zeros(len(_STATS))
        n_ev = len(self.surfaces)
        crossings = np.zeros(2 * max(n_ev, 1))
        log = np.zeros(2 * max(int(log_size), 1))
        monitor = np.zeros(4 * max(self.n_monitored, 1))
        if not delta > 0:
            raise CodegenError(f"delta={delta!r} must be > 0")
        code = self._run(n, _ptr(p), _ptr(x0), float(t0), times.size, _ptr(times), _ptr(X), float(rtol), float(atol),
                         float(h_init), float(h_max) if np.isfinite(h_max) else 1e300, int(max_steps), index.size,
                         index.ctypes.data_as(_LONG_P), _ptr(lower), _ptr(upper), _ptr(limit), n_ev,
                         int(bool(events) and n_ev > 0), event_tol, min_dwell, int(chatter_count), int(bool(sliding)), float(delta), _ptr(stats),
                         _ptr(crossings), int(log_size), _ptr(log), self.n_monitored, _ptr(monitor))
        table = dict(zip(_STATS, stats.tolist()))
        for key in _STATS:
            if key not in ("t_reached", "smallest_step", "largest_step", "time_sliding"):
                table[key] = int(table[key])
        table["crossings_located"] = {label: int(c) for label, c in zip(self.event_labels, crossings[:n_ev]) if c}
        table["crossings_stepped_over"] = {label: int(c) for label, c in zip(self.event_labels, crossings[n_ev:2 * n_ev])
                                           if c}
        written = table["samples_written"]
        logged = min(int(table["crossings_logged"]), int(log_size))
        events_seen = tuple((float(log[2 * k]), self.surfaces[int(log[2 * k + 1])][0]) for k in range(logged))
        watched = monitor[:4 * self.n_monitored].reshape(self.n_monitored, 4) if self.n_monitored else None
        return AdaptiveRun(X[:written].T.copy(), int(code), table, events_seen, watched)


def _ptr(array: np.ndarray):
    return array.ctypes.data_as(_DOUBLE_P)


def _library(rhs, events, jacobian, basename: str, config: CodegenConfig, monitor=None) -> Path:
    compiler = find_c_compiler()
    if compiler is None:
        raise CompilerNotFound("no C compiler found (looked at $CC, then cc, gcc, clang on PATH)")
    root = cache_folder(config)
    driver = DRIVER.read_text()
    with tempfile.TemporaryDirectory(dir=root, prefix=".adaptive-") as staging:
        generated, _ = write_c([rhs, events, jacobian, *([monitor] if monitor is not None else [])], basename, staging,
                               config=config)
        watched = (f"#define DZ_MONITOR {monitor.name()}\n#define DZ_MONITOR_WORK {monitor.name()}_work\n"
                   if monitor is not None else "")
        glue = (f"/* dzsym adaptive integrator of {basename}: generated; do not edit */\n"
                f'#include "{generated.name}"\n'
                f"#define DZ_RHS {rhs.name()}\n#define DZ_RHS_WORK {rhs.name()}_work\n"
                f"#define DZ_EVENTS {events.name()}\n#define DZ_EVENTS_WORK {events.name()}_work\n"
                f"#define DZ_EVJAC {jacobian.name()}\n#define DZ_EVJAC_WORK {jacobian.name()}_work\n"
                + watched) + driver
        glued = Path(staging) / f"{basename}_driver.c"
        glued.write_text(glue)
        source_sha256 = source_digest(generated.read_bytes() + glue.encode())
        digest = hashlib.sha256(generated.read_bytes() + glue.encode()
                                + " ".join(config.compiler_flags).encode()).hexdigest()[:16]
        target = root / f"{basename}-{digest}"
        library = target / f"{basename}.so"
        target.mkdir(parents=True, exist_ok=True)
        # Built from the C generated now, never from the cached copies (repaired here for readers).
        for fresh in (generated, glued):
            keep_copy(fresh, target / fresh.name)
        if verified(library, source_sha256):
            return library
        return compile_shared_library(glued, library, compiler=compiler, flags=config.compiler_flags,
                                      source_sha256=source_sha256)


def compiled_adaptive(loop: ClosedLoop, *, functions=None, config: CodegenConfig = DEFAULT_CONFIG,
                      quadratures=None, monitor=None, switches=()) -> AdaptiveIntegrator:
    """The compiled adaptive integrator of ``loop`` (cached by the hash of its C).

    Parameters
    ----------
    loop : ClosedLoop
    functions : LoopFunctions, optional
        In-memory Functions of ``loop`` (built when not given).
    config : CodegenConfig, keyword-only
    quadratures : casadi.Function, optional
        ``(t, x, p) -> q`` (SX, ``x`` the loop's states): integrated as states after the loop's,
        inside the step-size control (their error counts in each step's norm).
    switches : sequence of sympy.Expr
        The sympy expressions behind the quadratures and monitor: their switching surfaces are located too.
    monitor : casadi.Function, optional
        ``(t, [x; int q], p) -> m`` (SX, ``m`` of even length ``2 K``: ``f_1..f_K, g_1..g_K``), read at
        every accepted step (:attr:`AdaptiveRun.monitor`).

    Raises
    ------
    CompilerNotFound
        Without a C compiler (callers fall back, with a warning).
    CodegenError
        If the compiler fails.
    """
    if functions is not None and functions.compile_from is not None:
        functions = functions.compile_from
    if functions is None or not functions.rhs.is_a("SXFunction"):
        functions = loop_functions(loop)
    surfaces = switching_surfaces(loop, switches)
    rhs, n_q, n_mon, basename = functions.rhs, 0, 0, f"{c_basename(loop.name)}_adaptive"
    if quadratures is not None or monitor is not None:
        rhs, n_q = _augmented(loop, functions.rhs, quadratures)
        basename += "_watched"
        if monitor is not None:
            if monitor.size1_out(0) % 2:
                raise CodegenError(f"the monitor of {loop.name!r} returns {monitor.size1_out(0)} values; it needs "
                                   "an even number (f_1..f_K, g_1..g_K)")
            n_mon = monitor.size1_out(0) // 2
            monitor = casadi.Function(function_name(loop.name, "monitor"), [monitor.sx_in(i) for i in range(3)],
                                      monitor.call(monitor.sx_in()), ["t", "x", "p"], ["m"])
    events = event_function(loop, surfaces, n_states=len(loop.states) + n_q)
    library = _library(rhs, events, event_jacobian(events), basename, config, monitor)
    handle = ctypes.CDLL(str(library))
    run = handle.dz_adaptive_run
    L, D = ctypes.c_long, ctypes.c_double
    run.argtypes = [L, _DOUBLE_P, _DOUBLE_P, D, L, _DOUBLE_P, _DOUBLE_P, D, D, D, D, L, L, _LONG_P, _DOUBLE_P,
                    _DOUBLE_P, _DOUBLE_P, L, ctypes.c_int, D, D, L, ctypes.c_int, D,
                    _DOUBLE_P, _DOUBLE_P, L, _DOUBLE_P, L, _DOUBLE_P]
    run.restype = L
    return AdaptiveIntegrator(loop, library, surfaces, run, n_q, n_mon)


def _augmented(loop: ClosedLoop, rhs: casadi.Function, quadratures) -> tuple:
    """``((t, [x; z], p) -> [f(t, x, p); q(t, x, p)], n_q)``: the loop's rhs with the quadratures after it."""
    n_x = len(loop.states)
    n_q = 0 if quadratures is None else int(quadratures.size1_out(0))
    t = casadi.SX.sym("t")
    x = casadi.SX.sym("x", n_x + n_q)
    p = casadi.SX.sym("p", len(loop.parameters))
    parts = [rhs(t, x[:n_x], p)]
    if n_q:
        parts.append(quadratures(t, x[:n_x], p))
    return casadi.Function(function_name(loop.name, "rhs_watched"), [t, x, p], [casadi.vertcat(*parts)],
                           ["t", "x", "p"], ["dx"]), n_q
