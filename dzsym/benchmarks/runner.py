"""The benchmark behind ``dzsym bench``: one run, variants interleaved, medians, agreement checked.

For each problem (law S on paper 001's plant, theorem 2 on the LuGre link) it times, in one process
and interleaved (every repetition runs each variant once, in an order rotated by one each time):

``c_reference`` (``_final_only``, ``_full``)
    The hand-written C RK4 (``reference/<loop>_rk4.c``, ``-O3``) called through ctypes, keeping every
    ``decimation``-th state (the final state only, every state).
``dzsym_compiled`` (``_final_only``, ``_full``)
    dzsym's trajectory Function (a tower of calls of the generated RK4 step) emitted as one C file,
    compiled with the same flags and loaded with ``casadi.external``; the trajectory converted to
    NumPy is part of the time.
``dzsym_compiled_matched``
    The same at the coarsest step of ``dt_ladder`` whose error is no worse than
    ``lambdify_solve_ivp``'s: the fair per-run comparison with an adaptive solver.
``dzsym_simulate``
    :func:`dzsym.simulate.simulate` as a user calls it (chunked, outputs evaluated and screened).
``lambdify_solve_ivp``
    The usual Python way: ``sympy.lambdify`` of the right-hand side (``modules="math"``, the fastest
    lambdify for scalar calls) and ``scipy.integrate.solve_ivp`` (RK45, ``rtol=1e-6``, ``atol=1e-8``).
``dzsym_adaptive``
    dzsym's compiled adaptive integrator (:mod:`dzsym.codegen.adaptive`: Dormand-Prince 5(4) in C
    around the generated rhs, switching surfaces located as events, Filippov sliding, exact
    projection), final state only, at the loosest ``rtol`` of ``rtol_ladder`` (``atol = rtol/100``)
    no less accurate than ``lambdify_solve_ivp``; ``dzsym_adaptive_simulate`` the same through
    :func:`dzsym.simulate.simulate` (every state and output every ``decimation dt``);
    ``dzsym_adaptive_no_events`` the same integrator stepping blindly across the switches.
``casadi_cvodes_vm``
    What a CasADi user gets by default: ``casadi.integrator("cvodes")`` over the right-hand side as
    an SX expression (evaluated in CasADi's virtual machine), final state only, at the loosest
    tolerance of ``rtol_ladder`` no less accurate than ``lambdify_solve_ivp``.
``solve_ivp_compiled_rhs``
    ``solve_ivp`` (RK45, the same tolerances as ``lambdify_solve_ivp``) over dzsym's generated,
    compiled right-hand side (``casadi.external``, called through a reused ``Function.buffer``).
``diffrax_tsit5``, ``numbalsoda_lsoda``
    Other adaptive solvers on the same right-hand side (:mod:`dzsym.benchmarks.peers`), each at the
    loosest tolerance of ``rtol_ladder`` no less accurate than ``lambdify_solve_ivp``; skipped, saying
    why, where their optional packages (``dzsym[peers]``) are not installed.
``batch_threads`` / ``batch_serial``
    ``batch_draws`` dead-zone draws through ``Function.map`` with ``"thread"`` and ``"serial"``.

Notes
-----
Agreement: every RK4 variant at the benchmark step must end within ``agreement_tolerance`` of the
C reference's final state (same method, same step: only rounding may differ); the solvers of
different accuracy must end within ``accuracy_tolerance`` of the reference solution (the C RK4 at
``dt / reference_refinement``). A variant that misses is marked ``void``: its ratios are ``None``.
Differences are ``max_i |x_i - y_i| / max(1, |y_i|)``.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, replace
from importlib import metadata
from pathlib import Path

import casadi
import numpy as np
import sympy as sp

from dzsym.benchmarks.events import events_study
from dzsym.benchmarks.generated import compiled_trajectory
from dzsym.benchmarks.peers import PEERS, available, prepare
from dzsym.benchmarks.reference import load_reference
from dzsym.codegen.adaptive import compiled_adaptive
from dzsym.codegen.build import find_c_compiler
from dzsym.codegen.config import CODEGEN_OPTIONS, COMPILER_FLAGS, CodegenConfig, default_cache_directory
from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.functions import loop_functions
from dzsym.errors import ModelError
from dzsym.model.filtered_error import sat
from dzsym.prove.suite import claims_of, verify
from dzsym.simulate.integrate import functions_for, projection_bounds, simulate

__all__ = [
    "FULL",
    "QUICK",
    "BenchConfig",
    "agreement",
    "interleaved",
    "run_benchmarks",
    "state_difference",
]



@dataclass(frozen=True)
class BenchConfig:
    """What ``dzsym bench`` runs (``QUICK`` for ``--quick``, ``FULL`` otherwise).

    Parameters
    ----------
    t_final, dt : float
        Simulated seconds and RK4 step of the per-step comparisons.
    decimation : int
        The trajectory keeps every ``decimation``-th state.
    reps, slow_reps : int
        Timed repetitions of the fast variants and of ``lambdify_solve_ivp`` / ``dzsym_simulate``.
    batch_draws, batch_t_final, threads : int, float, int
        The dead-zone batch through ``Function.map``.
    sweep_draws, sweep_t_final, sweep_chunk : int, float, int
        The streamed sweep whose peak memory is measured (a subprocess, law S).
    prove : bool
        Also time every bundled claim of the prover.
    reference_refinement : int
        The reference solution is the C RK4 at ``dt / reference_refinement``.
    agreement_tolerance, accuracy_tolerance : float
        See the module's Notes.
    dt_ladder : tuple of float
        Candidate steps for ``dzsym_compiled_matched``.
    rtol_ladder : tuple of float
        Candidate relative tolerances (loosest first; ``atol = rtol / 100``) for ``dzsym_adaptive``
        and ``casadi_cvodes_vm``.
    cvodes_max_seconds : float
        A CVODES tolerance whose single run takes longer than this is not tried tighter.
    directory : str, optional
        Where compiled libraries are cached; a folder under the system's temporary directory by default.
    """

    t_final: float = 50.0
    dt: float = 1e-4
    decimation: int = 10
    reps: int = 7
    slow_reps: int = 3
    batch_draws: int = 64
    batch_t_final: float = 5.0
    threads: int = 2
    sweep_draws: int = 10_000
    sweep_t_final: float = 0.5
    sweep_chunk: int = 200
    prove: bool = True
    reference_refinement: int = 10
    agreement_tolerance: float = 1e-8
    accuracy_tolerance: float = 1e-3
    dt_ladder: tuple = (5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4)
    rtol_ladder: tuple = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 1e-9, 1e-10)
    cvodes_max_seconds: float = 20.0
    directory: str | None = None
    seed: int = 2026


FULL = BenchConfig()
QUICK = replace(FULL, t_final=10.0, reps=5, slow_reps=2, batch_draws=16, batch_t_final=2.0, sweep_t_final=0.1)

TARGETS = {
    "compiled_vs_c": 1.3,
    "thread_speedup": 1.7,
    "sweep_peak_mib": 1024.0,
}


def state_difference(x, y) -> float:
    """``max_i |x_i - y_i| / max(1, |y_i|)``; ``inf`` if either holds a non-finite entry."""
    x, y = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape or not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        return float("inf")
    return float(np.max(np.abs(x - y) / np.maximum(1.0, np.abs(y))))


def agreement(x, against, *, tolerance: float, against_name: str) -> dict:
    """``{"against", "difference", "tolerance", "agrees"}`` for a final state ``x``."""
    difference = state_difference(x, against)
    return {"against": against_name, "difference": difference, "tolerance": tolerance,
            "agrees": bool(difference <= tolerance)}


def interleaved(variants: dict, *, rotate: bool = True) -> dict:
    """Time ``{name: (callable, repetitions)}`` interleaved: round ``r`` runs each variant still
    needing repetitions once, the order rotated by ``r``. Returns ``{name: [seconds, ...]}``."""
    names = list(variants)
    times = {name: [] for name in names}
    rounds = max((reps for _, reps in variants.values()), default=0)
    for r in range(rounds):
        order = names[r % len(names):] + names[:r % len(names)] if rotate and names else names
        for name in order:
            call, reps = variants[name]
            if r < reps:
                started = time.perf_counter()
                call()
                times[name].append(time.perf_counter() - started)
    return times


class _CpuMeter:
    """CPU time used by other processes while a block runs (cores), from ``/proc/stat``."""

    def __enter__(self):
        self.start = self._sample()
        return self

    def __exit__(self, *exc):
        self.stop = self._sample()
        return False

    @staticmethod
    def _sample():
        wall = time.perf_counter()
        own = resource.getrusage(resource.RUSAGE_SELF)
        try:
            fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
            busy = sum(fields[:8]) - fields[3] - fields[4]
        except (OSError, ValueError, IndexError):
            busy = None
        return wall, own.ru_utime + own.ru_stime, busy

    def other_cores(self) -> float | None:
        (w0, o0, b0), (w1, o1, b1) = self.start, self.stop
        if b0 is None or b1 is None or w1 <= w0:
            return None
        hz = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
        return max(0.0, ((b1 - b0) / hz - (o1 - o0)) / (w1 - w0))


def _cache_directory(config: BenchConfig) -> Path:
    if config.directory is not None:
        return Path(config.directory)
    return default_cache_directory() / "bench"


# --- the usual Python way -------------------------------------------------------------------


def _stable_tuning_errors(expr):
    """``R + C sat(A)`` with ``R = -C A`` rewritten ``-C (A - sat(A))``, as dzsym's translator does,
    so that lambdify integrates the same ODE: exactly 0 inside the boundary layer, where the literal
    form leaves a rounding residue that ``sign`` would turn into +-1."""
    def split(node):
        if not isinstance(node, sp.Add):
            return None
        terms = [a for a in node.args if isinstance(a, sp.Mul) and sum(isinstance(f, sat) for f in a.args) == 1]
        if len(terms) != 1:
            return None
        (saturation,) = [f for f in terms[0].args if isinstance(f, sat)]
        coefficient = terms[0] / saturation
        if sp.expand(node - terms[0] + coefficient * saturation.args[0]) != 0:
            return None
        return coefficient, saturation

    def rewrite(node):
        coefficient, saturation = split(node)
        return sp.Mul(-coefficient, sp.Add(saturation.args[0], -saturation, evaluate=False), evaluate=False)

    return expr.replace(lambda node: split(node) is not None, rewrite)


def lambdified_rhs(loop):
    """``f(t, x, p) -> list`` from ``sympy.lambdify`` (``math`` module, scalar calls)."""
    table = {"sat": lambda a: min(1.0, max(-1.0, a)), "sign": lambda a: float((a > 0) - (a < 0))}
    rhs = [_stable_tuning_errors(e) for e in loop.rhs]
    return sp.lambdify((loop.time, loop.states, loop.parameters), rhs, modules=[table, "math"])


def _solve_ivp_run(f, x0, p, t_final):
    from scipy.integrate import solve_ivp  # deferred: scipy is 0.3 s of every dzsym command's start-up

    solution = solve_ivp(lambda t, y: f(t, y, p), (0.0, t_final), x0, method="RK45", rtol=1e-6, atol=1e-8)
    if solution.status != 0:
        return np.full_like(x0, np.nan), int(solution.nfev)
    return solution.y[:, -1].copy(), int(solution.nfev)


def buffered_rhs(function, n_parameters):
    """``f(t, y, p) -> ndarray``: a compiled ``(t, x, p) -> xdot`` Function called through one reused
    ``Function.buffer`` (no DM conversion, no allocation but the returned copy)."""
    t_in, x_in, p_in = np.zeros(1), np.zeros(function.numel_in(1)), np.zeros(n_parameters)
    out = np.zeros(function.numel_out(0))
    buffer, run = function.buffer()
    for i, array in enumerate((t_in, x_in, p_in)):
        buffer.set_arg(i, memoryview(array))
    buffer.set_res(0, memoryview(out))

    def f(t, y, p):
        t_in[0] = t
        x_in[:] = y
        p_in[:] = p
        run()
        return out.copy()
    f.buffer = buffer  # the buffer must outlive every call of run
    return f


def cvodes_vm(functions, x0, t_final, rtol, atol):
    """CasADi's CVODES over the in-memory SX right-hand side (its virtual machine), ``(x0, p) -> xf``."""
    t = casadi.SX.sym("t")
    x = casadi.SX.sym("x", x0.size)
    q = casadi.SX.sym("p", functions.rhs.numel_in(2))
    ode = functions.rhs(t, x, q)
    return casadi.integrator("cvodes_vm", "cvodes", {"x": x, "p": q, "t": t, "ode": ode}, 0.0, t_final,
                             {"abstol": atol, "reltol": rtol, "max_num_steps": 10**7})


# --- one problem ----------------------------------------------------------------------------


def _steps(t_final, dt):
    n = round(t_final / dt)
    return n if n >= 1 and abs(n * dt - t_final) <= 1e-9 * max(1.0, t_final) else None


def _draws(loop, count, seed):
    """``count`` dead-zone draws as a parameter matrix (column 0: the nominal dead zone)."""
    rng = np.random.default_rng(seed)
    p = np.array(loop.parameter_vector(), dtype=float)
    P = np.tile(p[:, None], (1, count))
    names = [str(s) for s in loop.parameters]
    ranges = {"b_r": (0.3, 0.7), "b_l": (-0.8, -0.4), "m_r": (0.8, 1.25), "m_l": (0.8, 1.25)}
    for name, (lo, hi) in ranges.items():
        P[names.index(name), 1:] = rng.uniform(lo, hi, count - 1)
    return P


def _median(values):
    return float(statistics.median(values)) if values else None


def run_problem(case, config: BenchConfig, directory: Path, progress=print) -> dict:
    """Time every variant on a case's loop against its benchmark's hand-written C; see the module docstring."""
    name = case.name
    loop = case.require_loop("benchmarked")
    p = np.array(loop.parameter_vector(), dtype=float)
    x0 = np.array(loop.initial_state, dtype=float)
    dt, t_final, dec = config.dt, config.t_final, config.decimation
    n = _steps(t_final, dt)
    if n is None or n % dec:
        raise ModelError(f"t_final={t_final!r} must be a whole number of steps dt={dt!r}, and that number "
                         f"a multiple of decimation={dec}")
    setup = {}
    progress(f"[{name}] compiling the C reference and the generated trajectories ({n} steps)")
    started = time.perf_counter()
    reference = load_reference(case, directory)
    setup["c_reference_compile"] = time.perf_counter() - started
    functions = loop_functions(loop)
    trajectories = {}
    for label, decimation in (("dzsym_compiled", dec), ("dzsym_compiled_final_only", n),
                              ("dzsym_compiled_full", 1)):
        trajectories[label], setup[f"{label}_generate_and_compile"] = compiled_trajectory(
            functions, n, decimation, directory)
    started = time.perf_counter()
    simulate_functions = functions_for(loop, compiled=True)
    setup["dzsym_simulate_compile"] = time.perf_counter() - started
    started = time.perf_counter()
    f_lambdified = lambdified_rhs(loop)
    setup["lambdify"] = time.perf_counter() - started

    finals, extra = {}, {}

    def generated(label):
        function = trajectories[label]

        def call():
            # The trajectory lands in NumPy arrays (Function.buffer; part of the cost, as for the C).
            x_final, _X = evaluate(function, 0.0, x0, p, dt)
            finals[label] = x_final.ravel()
        return call

    def c_variant(label, decimation):
        def call():
            finals[label] = reference.run(x0, p, dt=dt, n_steps=n, decimation=decimation)[0]
        return call

    def simulate_call():
        run = simulate(loop, t_final=t_final, dt=dt, decimation=dec, functions=simulate_functions)
        finals["dzsym_simulate"] = run.states()[-1]

    def ivp_call():
        finals["lambdify_solve_ivp"], extra["rhs_calls"] = _solve_ivp_run(f_lambdified, x0, p, t_final)

    calls = {
        "c_reference": (c_variant("c_reference", dec), config.reps),
        "c_reference_final_only": (c_variant("c_reference_final_only", None), config.reps),
        "c_reference_full": (c_variant("c_reference_full", 1), config.reps),
        "dzsym_compiled": (generated("dzsym_compiled"), config.reps),
        "dzsym_compiled_final_only": (generated("dzsym_compiled_final_only"), config.reps),
        "dzsym_compiled_full": (generated("dzsym_compiled_full"), config.reps),
        "dzsym_simulate": (simulate_call, config.slow_reps),
        "lambdify_solve_ivp": (ivp_call, config.slow_reps),
    }
    progress(f"[{name}] warm-up pass and reference solution (C RK4 at dt/{config.reference_refinement})")
    for call, _ in calls.values():
        call()
    started = time.perf_counter()
    x_ref, _ = reference.run(x0, p, dt=dt / config.reference_refinement, n_steps=n * config.reference_refinement)
    reference_seconds = time.perf_counter() - started
    ivp_error = state_difference(finals["lambdify_solve_ivp"], x_ref)

    # The coarsest step whose RK4 error is no worse than solve_ivp's (searched with the C reference).
    matched = None
    for candidate in config.dt_ladder:
        n_c = _steps(t_final, candidate)
        if n_c is None or n_c % dec or candidate < dt:
            continue
        x_c, _ = reference.run(x0, p, dt=candidate, n_steps=n_c)
        if state_difference(x_c, x_ref) <= ivp_error:
            matched = (candidate, n_c)
            break
    if matched is not None:
        dt_m, n_m = matched
        f_matched, setup["dzsym_compiled_matched_generate_and_compile"] = compiled_trajectory(
            functions, n_m, dec, directory)

        def matched_call():
            x_final, _X = evaluate(f_matched, 0.0, x0, p, dt_m)
            finals["dzsym_compiled_matched"] = x_final.ravel()
        matched_call()
        calls["dzsym_compiled_matched"] = (matched_call, config.reps)

    # dzsym's adaptive integrator, CasADi's CVODES (virtual machine) and solve_ivp over the compiled rhs.
    started = time.perf_counter()
    adaptive = compiled_adaptive(loop, functions=functions, config=CodegenConfig(cache_directory=directory))
    setup["dzsym_adaptive_compile"] = time.perf_counter() - started
    bounds = projection_bounds(loop, p)
    t_end = np.array([t_final])
    tolerances, tries = {}, {}

    def adaptive_final(rtol, events=True):
        result = adaptive.run(x0, p, 0.0, t_end, rtol=rtol, atol=rtol / 100, projection=bounds, events=events)
        return (result.X[:, -1] if result.code == 0 else np.full_like(x0, np.nan)), result.stats

    def cvodes_final(integrator):
        try:
            return np.array(integrator(x0=x0, p=p)["xf"], dtype=float).ravel()
        except RuntimeError:
            return np.full_like(x0, np.nan)

    def loosest(label, run_at):
        """The loosest rtol of the ladder whose error is no worse than solve_ivp's."""
        tries[label] = []
        for rtol in config.rtol_ladder:
            began = time.perf_counter()
            x_try = run_at(rtol)
            seconds = time.perf_counter() - began
            error = state_difference(x_try, x_ref)
            tries[label].append({"rtol": rtol, "error_vs_reference": error, "seconds": seconds})
            if error <= ivp_error:
                return rtol
            if seconds > config.cvodes_max_seconds:
                break
        return None

    rtol_a = loosest("dzsym_adaptive", lambda rtol: adaptive_final(rtol)[0])
    if rtol_a is not None:
        tolerances["dzsym_adaptive"] = rtol_a
        _, extra["adaptive_stats"] = adaptive_final(rtol_a)
        _, extra["adaptive_no_events_stats"] = adaptive_final(rtol_a, events=False)

        def adaptive_call():
            finals["dzsym_adaptive"] = adaptive_final(rtol_a)[0]

        def adaptive_blind_call():
            finals["dzsym_adaptive_no_events"] = adaptive_final(rtol_a, events=False)[0]

        def adaptive_simulate_call():
            run = simulate(loop, t_final=t_final, dt=dt * dec, method="adaptive", rtol=rtol_a, atol=rtol_a / 100,
                           functions=simulate_functions)
            finals["dzsym_adaptive_simulate"] = run.states()[-1]
        for label, call in (("dzsym_adaptive", adaptive_call), ("dzsym_adaptive_no_events", adaptive_blind_call),
                            ("dzsym_adaptive_simulate", adaptive_simulate_call)):
            call()
            calls[label] = (call, config.reps)
    cvodes_integrators = {}

    def cvodes_at(rtol):
        cvodes_integrators[rtol] = cvodes_vm(functions, x0, t_final, rtol, rtol / 100)
        return cvodes_final(cvodes_integrators[rtol])
    rtol_c = loosest("casadi_cvodes_vm", cvodes_at)
    if rtol_c is not None:
        tolerances["casadi_cvodes_vm"] = rtol_c
        integrator = cvodes_integrators[rtol_c]

        def cvodes_call():
            finals["casadi_cvodes_vm"] = cvodes_final(integrator)
        cvodes_call()
        calls["casadi_cvodes_vm"] = (cvodes_call, config.slow_reps)
    f_compiled = buffered_rhs(simulate_functions.rhs, len(p))

    def ivp_compiled_call():
        finals["solve_ivp_compiled_rhs"], extra["compiled_rhs_calls"] = _solve_ivp_run(f_compiled, x0, p, t_final)
    ivp_compiled_call()
    calls["solve_ivp_compiled_rhs"] = (ivp_compiled_call, config.slow_reps)

    # The peers (diffrax, numbalsoda) on the right-hand side solve_ivp integrates, where installed.
    skipped = {}
    for peer in PEERS:
        reason = available(peer)
        if reason is None:
            progress(f"[{name}] {peer.label}: compiling")
            run_peer, setup[f"{peer.label}_compile"] = prepare(peer, loop, [_stable_tuning_errors(e) for e in loop.rhs],
                                                               x0, p, t_final)
            rtol_peer = loosest(peer.label, lambda rtol, run_peer=run_peer: run_peer(rtol)[0])
            if rtol_peer is None:
                continue  # reported with its ladder: no tolerance as accurate as solve_ivp
            tolerances[peer.label] = rtol_peer
            extra[f"{peer.label}_stats"] = run_peer(rtol_peer)[1]

            def peer_call(label=peer.label, run_peer=run_peer, rtol=rtol_peer):
                finals[label] = run_peer(rtol)[0]
            peer_call()
            calls[peer.label] = (peer_call, config.slow_reps)
        else:
            skipped[peer.label] = reason
            progress(f"[{name}] {peer.label}: skipped, {reason} (pip install 'dzsym[peers]')")

    progress(f"[{name}] timing {len(calls)} variants, interleaved ({config.reps} / {config.slow_reps} repetitions)")
    times = interleaved(calls)

    descriptions = {
        "c_reference": f"hand-written C RK4 (-O3), every {dec}th state kept",
        "c_reference_final_only": "hand-written C RK4 (-O3), final state only",
        "c_reference_full": "hand-written C RK4 (-O3), every state kept",
        "dzsym_compiled": f"generated C trajectory via casadi.external, decimated by {dec}",
        "dzsym_compiled_final_only": "generated C trajectory via casadi.external, final state only",
        "dzsym_compiled_full": "generated C trajectory via casadi.external, every state",
        "dzsym_compiled_matched": "generated C, decimated, at the coarsest dt no less accurate than solve_ivp",
        "dzsym_simulate": "dzsym.simulate.simulate (external step, chunks, outputs, screening)",
        "lambdify_solve_ivp": "sympy.lambdify (math) + scipy solve_ivp RK45, rtol 1e-6, atol 1e-8",
        "dzsym_adaptive": "dzsym compiled Dormand-Prince 5(4) with located switching events, final state",
        "dzsym_adaptive_no_events": "the same integrator stepping blindly across the switches, final state",
        "dzsym_adaptive_simulate": f"dzsym.simulate.simulate(method='adaptive'), every state and output every "
                                   f"{dec} dt",
        "casadi_cvodes_vm": "casadi.integrator('cvodes') over the SX rhs (CasADi's virtual machine), final state",
        "solve_ivp_compiled_rhs": "scipy solve_ivp RK45 (rtol 1e-6, atol 1e-8) over dzsym's compiled rhs",
        **{peer.label: peer.description for peer in PEERS},
    }
    c_base = {"c_reference": "c_reference", "dzsym_compiled": "c_reference",
              "dzsym_compiled_final_only": "c_reference_final_only", "dzsym_compiled_full": "c_reference_full",
              "c_reference_final_only": "c_reference_final_only", "c_reference_full": "c_reference_full",
              "dzsym_simulate": "c_reference", "dzsym_compiled_matched": "c_reference",
              "lambdify_solve_ivp": "c_reference", "dzsym_adaptive": "c_reference",
              "dzsym_adaptive_no_events": "c_reference", "dzsym_adaptive_simulate": "c_reference",
              "casadi_cvodes_vm": "c_reference", "solve_ivp_compiled_rhs": "c_reference",
              **{peer.label: "c_reference" for peer in PEERS}}
    variants = {}
    for label, values in times.items():
        seconds = _median(values)
        entry = {"description": descriptions[label], "seconds_per_run": seconds, "repetitions": len(values),
                 "times": values, "final_state": finals[label].tolist(),
                 "error_vs_reference": state_difference(finals[label], x_ref)}
        if label in ("lambdify_solve_ivp", "solve_ivp_compiled_rhs"):
            calls_made = extra["rhs_calls" if label == "lambdify_solve_ivp" else "compiled_rhs_calls"]
            entry["rhs_calls"] = calls_made
            entry["us_per_rhs_call"] = seconds / calls_made * 1e6
            entry["agreement"] = agreement(finals[label], x_ref, tolerance=config.accuracy_tolerance,
                                           against_name="reference solution")
        elif label in tolerances and not label.startswith(("dzsym_adaptive", "casadi_cvodes")):  # a peer
            entry["rtol"], entry["atol"] = tolerances[label], tolerances[label] / 100
            entry["ladder"] = tries[label]
            entry["integrator"] = extra.get(f"{label}_stats") or {}
            entry["switches"] = next(peer.switches for peer in PEERS if peer.label == label)
            entry["agreement"] = agreement(finals[label], x_ref, tolerance=config.accuracy_tolerance,
                                           against_name="reference solution")
        elif label.startswith(("dzsym_adaptive", "casadi_cvodes")):
            rtol = tolerances["casadi_cvodes_vm" if label.startswith("casadi") else "dzsym_adaptive"]
            entry["rtol"], entry["atol"] = rtol, rtol / 100
            entry["ladder"] = tries["casadi_cvodes_vm" if label.startswith("casadi") else "dzsym_adaptive"]
            if label == "dzsym_adaptive":
                entry["integrator"] = {k: v for k, v in extra["adaptive_stats"].items()
                                       if not k.startswith("crossings")}
            elif label == "dzsym_adaptive_no_events":
                entry["integrator"] = {k: v for k, v in extra["adaptive_no_events_stats"].items()
                                       if not k.startswith("crossings")}
            entry["agreement"] = agreement(finals[label], x_ref, tolerance=config.accuracy_tolerance,
                                           against_name="reference solution")
        elif label == "dzsym_compiled_matched":
            entry["dt"] = matched[0]
            entry["ns_per_step"] = seconds / matched[1] * 1e9
            entry["agreement"] = agreement(finals[label], x_ref, tolerance=config.accuracy_tolerance,
                                           against_name="reference solution")
        else:
            entry["ns_per_step"] = seconds / n * 1e9
            entry["agreement"] = agreement(finals[label], finals["c_reference"], tolerance=config.agreement_tolerance,
                                           against_name="c_reference")
        variants[label] = entry
    for label, entry in variants.items():
        base = variants[c_base[label]]
        entry["void"] = not (entry["agreement"]["agrees"] and base["agreement"]["agrees"])
        entry["ratio_to_c"] = None if entry["void"] else entry["seconds_per_run"] / base["seconds_per_run"]
        entry["ratio_to_c_against"] = c_base[label]
    ivp = variants["lambdify_solve_ivp"]
    for label in ("dzsym_compiled", "dzsym_compiled_matched", "dzsym_simulate", "c_reference", "dzsym_adaptive",
                  "dzsym_adaptive_no_events", "dzsym_adaptive_simulate", "casadi_cvodes_vm", "solve_ivp_compiled_rhs",
                  *(peer.label for peer in PEERS)):
        if label in variants:
            entry = variants[label]
            comparable = not (entry["void"] or ivp["void"])
            entry["speedup_vs_solve_ivp"] = (ivp["seconds_per_run"] / entry["seconds_per_run"]) if comparable else None
            entry["as_accurate_as_solve_ivp"] = bool(entry["error_vs_reference"] <= ivp["error_vs_reference"])

    final = variants["dzsym_compiled_final_only"]["seconds_per_run"]
    output_cost = {
        "final_state_only": 1.0,
        f"decimation_{dec}": variants["dzsym_compiled"]["seconds_per_run"] / final,
        "full": variants["dzsym_compiled_full"]["seconds_per_run"] / final,
        "c_reference": {f"decimation_{dec}": variants["c_reference"]["seconds_per_run"]
                        / variants["c_reference_final_only"]["seconds_per_run"],
                        "full": variants["c_reference_full"]["seconds_per_run"]
                        / variants["c_reference_final_only"]["seconds_per_run"]},
    }
    progress(f"[{name}] error against a fine reference versus cost: adaptive with and without events, RK4 blind")
    study = events_study(adaptive, reference, x0, p, bounds, t_final, rk4_check=x_ref, reps=config.reps)
    batch = run_batch(loop, reference, functions, config, directory, progress)
    return {
        "name": name, "title": case.benchmark.title, "speedup_target": case.benchmark.speedup_target,
        "t_final": t_final, "dt": dt, "n_steps": n,
        "decimation": dec, "n_states": len(loop.states), "setup_seconds": setup,
        "reference_solution": {"method": f"hand-written C RK4 at dt/{config.reference_refinement}",
                               "seconds": reference_seconds, "final_state": x_ref.tolist()},
        "variants": variants, "output_cost": output_cost, "batch": batch,
        "adaptive_speedup_target": getattr(case.benchmark, "adaptive_speedup_target", None),
        "ladders": tries, "events_study": study, "peers_skipped": skipped,
    }


def run_batch(loop, reference, functions, config: BenchConfig, directory: Path, progress=print) -> dict:
    """``batch_draws`` dead-zone draws through ``Function.map``, ``"thread"`` against ``"serial"``."""
    dt, dec, count = config.dt, config.decimation, config.batch_draws
    n = _steps(config.batch_t_final, dt)
    x0 = np.array(loop.initial_state, dtype=float)
    P = _draws(loop, count, config.seed)
    trajectory, compile_seconds = compiled_trajectory(functions, n, dec, directory)
    threaded = trajectory.map(count, "thread", config.threads)
    serial = trajectory.map(count, "serial")
    t0s, X0, dts = np.zeros(count), np.tile(x0[:, None], (1, count)), np.full(count, dt)
    results = {}

    def mapped(label, function):
        def call():
            x_final, _X = evaluate(function, t0s, X0, P, dts)
            results[label] = x_final
        return call

    def c_loop():
        results["c_reference_loop"] = np.column_stack(
            [reference.run(x0, P[:, j], dt=dt, n_steps=n, decimation=dec)[0] for j in range(count)])

    calls = {"batch_threads": (mapped("batch_threads", threaded), config.reps),
             "batch_serial": (mapped("batch_serial", serial), config.reps),
             "c_reference_loop": (c_loop, config.reps)}
    progress(f"[{loop.name}] batch of {count} draws x {n} steps: threads={config.threads} vs serial")
    for call, _ in calls.values():
        call()
    with _CpuMeter() as meter:
        times = interleaved(calls)
    same = agreement(results["batch_threads"], results["batch_serial"], tolerance=0.0, against_name="batch_serial")
    nominal = agreement(results["batch_serial"][:, 0], results["c_reference_loop"][:, 0],
                        tolerance=config.agreement_tolerance, against_name="c_reference (draw 0, nominal)")
    all_draws = agreement(results["batch_serial"], results["c_reference_loop"],
                          tolerance=config.agreement_tolerance, against_name="c_reference_loop (every draw)")
    void = not (same["agrees"] and nominal["agrees"] and all_draws["agrees"])
    medians = {label: _median(values) for label, values in times.items()}
    others = meter.other_cores()
    return {
        "draws": count, "t_final": config.batch_t_final, "n_steps": n, "threads": config.threads,
        "setup_seconds": compile_seconds,
        "seconds": medians, "times": times,
        "ns_per_step": {label: s / (n * count) * 1e9 for label, s in medians.items()},
        "thread_speedup": None if void else medians["batch_serial"] / medians["batch_threads"],
        "serial_ratio_to_c": None if void else medians["batch_serial"] / medians["c_reference_loop"],
        "agreement": {"threads_vs_serial": same, "nominal_vs_c": nominal, "draws_vs_c": all_draws},
        "void": void,
        "other_processes_cores": others,
        "cores_free": None if others is None else bool(others < 0.25),
    }


# --- the streamed sweep and the provers -----------------------------------------------------


def run_sweep(case, config: BenchConfig, directory: Path, progress=print) -> dict:
    """The streamed sweep of :mod:`dzsym.benchmarks.sweep` of ``case`` in a fresh subprocess (its peak memory)."""
    arguments = [sys.executable, "-m", "dzsym.benchmarks.sweep", case.origin or case.name, "--draws",
                 str(config.sweep_draws), "--t-final", repr(config.sweep_t_final), "--dt", repr(config.dt),
                 "--decimation", str(config.decimation), "--chunk", str(config.sweep_chunk), "--threads",
                 str(config.threads), "--directory", str(directory), "--seed", str(config.seed)]
    progress(f"[sweep] {config.sweep_draws} draws x {config.sweep_t_final} s of {case.name}, streamed, in a subprocess")
    completed = subprocess.run(arguments, capture_output=True, text=True, check=False, timeout=1800)
    if completed.returncode != 0:
        return {"error": completed.stderr.strip()[-2000:], "command": arguments[1:]}
    return {"law": case.name, **json.loads(completed.stdout)}


def run_provers(cases, progress=print) -> list:
    """Seconds per claim of ``cases``."""
    progress(f"[provers] every claim of {', '.join(c.name for c in cases)}")
    verdicts = verify(claims_of(cases))
    return [{"derivation": v.derivation, "claim_id": v.claim_id, "verdict": v.verdict,
             "seconds": float(v.seconds), "method": v.method} for v in verdicts]


# --- the whole run --------------------------------------------------------------------------


def _targets(problems, sweep) -> list:
    rows = []
    for problem in problems:
        name, variants, batch = problem["name"], problem["variants"], problem["batch"]
        ratio = variants["dzsym_compiled"]["ratio_to_c"]
        rows.append({"target": f"dzsym_compiled <= {TARGETS['compiled_vs_c']}x c_reference per step "
                     f"(decimation {problem['decimation']})", "problem": name, "measured": ratio,
                     "met": None if ratio is None else ratio <= TARGETS["compiled_vs_c"]})
        goal = problem.get("speedup_target")
        if goal is not None:
            best = variants.get("dzsym_compiled_matched") or variants["dzsym_compiled"]
            speedup = best.get("speedup_vs_solve_ivp")
            accurate = best.get("as_accurate_as_solve_ivp")
            rows.append({"target": f">= {goal:g}x faster than lambdify_solve_ivp per run, as accurate",
                         "problem": name, "measured": speedup,
                         "met": None if speedup is None else bool(speedup >= goal and accurate),
                         "note": f"dt = {best.get('dt', problem['dt'])}"})
        goal = problem.get("adaptive_speedup_target")
        adaptive = variants.get("dzsym_adaptive")
        if goal is not None:
            speedup = None if adaptive is None else adaptive.get("speedup_vs_solve_ivp")
            accurate = None if adaptive is None else adaptive.get("as_accurate_as_solve_ivp")
            rows.append({"target": f"dzsym_adaptive >= {goal:g}x faster than lambdify_solve_ivp per run, as accurate",
                         "problem": name, "measured": speedup,
                         "met": None if speedup is None else bool(speedup >= goal and accurate),
                         "note": "no rtol of the ladder was as accurate" if adaptive is None else
                         f"rtol = {adaptive['rtol']:g}"})
        cvodes = variants.get("casadi_cvodes_vm")
        if adaptive is not None:
            ratio = None if cvodes is None or cvodes["void"] or adaptive["void"] else \
                cvodes["seconds_per_run"] / adaptive["seconds_per_run"]
            rows.append({"target": "dzsym_adaptive faster than casadi_cvodes_vm per run, both as accurate as solve_ivp",
                         "problem": name, "measured": ratio, "met": None if ratio is None else ratio > 1.0,
                         "note": "CVODES reached no tolerance as accurate" if cvodes is None else
                         f"CVODES at rtol = {cvodes['rtol']:g}"})
        speedup = batch["thread_speedup"]
        rows.append({"target": f"batch on {batch['threads']} threads >= {TARGETS['thread_speedup']}x serial",
                     "problem": name, "measured": speedup,
                     "met": None if speedup is None else speedup >= TARGETS["thread_speedup"],
                     "note": "cores free" if batch["cores_free"] else
                     f"other processes used {batch['other_processes_cores']:.2f} cores during the batch"
                     if batch["other_processes_cores"] is not None else "load unknown"})
    peak = sweep.get("peak_rss_mib")
    rows.append({"target": f"peak memory of a {sweep.get('draws', '?')}-draw sweep < {TARGETS['sweep_peak_mib']:g} MiB",
                 "problem": sweep.get("law", "-"), "measured": peak,
                 "met": None if peak is None else peak < TARGETS["sweep_peak_mib"]})
    return rows


def machine_info() -> dict:
    compiler = find_c_compiler()
    version = None
    if compiler:
        try:
            version = subprocess.run([compiler, "--version"], capture_output=True, text=True, check=False,
                                     timeout=30).stdout.splitlines()[0]
        except (OSError, IndexError, subprocess.SubprocessError):
            version = None
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(), "casadi": casadi.__version__,
            "numpy": np.__version__, "scipy": metadata.version("scipy"), "sympy": sp.__version__,
            "compiler": version, "compiler_flags": list(COMPILER_FLAGS),
            "load_average_at_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}


def run_benchmarks(cases, config: BenchConfig = FULL, *, provers=(), progress=print,
                   command: str = "dzsym bench") -> dict:
    """Run every benchmark of ``config`` on ``cases`` and return the JSON-ready results.

    Parameters
    ----------
    cases : sequence of Case
        Each with a benchmark (its hand-written C reference); the first is also swept.
    config : BenchConfig
    provers : sequence of Case
        Cases whose claims the provers are timed on (when ``config.prove``).

    Returns
    -------
    dict
        ``{"problems": [{"name", "variants": {"c_reference": {...}, "dzsym_compiled": {...}, ...},
        "output_cost", "batch", ...}], "sweep", "provers", "targets", "machine", "config"}``.
    """
    started = time.perf_counter()
    directory = _cache_directory(config)
    directory.mkdir(parents=True, exist_ok=True)
    machine = machine_info()
    problems = [run_problem(case, config, directory, progress) for case in cases]
    sweep = run_sweep(cases[0], config, directory, progress) if config.sweep_draws and cases else {}
    timed = run_provers(provers, progress) if config.prove and provers else []
    if hasattr(os, "getloadavg"):
        machine["load_average_at_end"] = list(os.getloadavg())
    return {
        "benchmark": "dzsym bench", "command": command,
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": machine, "config": asdict(config), "codegen_options": CODEGEN_OPTIONS,
        "problems": problems, "sweep": sweep, "provers": timed, "targets": _targets(problems, sweep),
        "seconds": time.perf_counter() - started,
    }
