"""Other adaptive solvers beside dzsym's in ``dzsym bench``: diffrax (JAX) and numbalsoda (LSODA from numba).

Each integrates the right-hand side that ``lambdify_solve_ivp`` integrates (the loop's, with the tuning
errors written as dzsym's translator writes them, :func:`dzsym.benchmarks.runner.lambdified_rhs`), from
the same initial state and parameters, and is timed on its final state at the loosest tolerance of the
benchmark's ladder that is no less accurate than solve_ivp (``atol = rtol/100``), like CasADi's CVODES.

``diffrax_tsit5``
    ``diffrax.diffeqsolve`` with Tsit5 and a PID step-size controller, the right-hand side from
    ``sympy.lambdify(modules="jax")``, compiled once by ``jax.jit`` (the tolerances are traced
    arguments, so the ladder does not recompile), in double precision; only the final state is saved.
``numbalsoda_lsoda``
    ``numbalsoda.lsoda`` (LSODA, switching between Adams and BDF) over the right-hand side from
    ``sympy.lambdify(modules="math")`` compiled by numba into a C callback.

Neither locates a switch. The law's switches (``sat`` at the boundary layer, ``sign`` of ``s_eps``, the
projections) are discontinuities of the right-hand side or of its derivative, and both solvers step
across them blindly, as solve_ivp and CVODES do: the error test rejects and shrinks the step at each
crossing until the jump fits in it, and where the loop slides on ``|s| = eps`` (theorem 2) it chatters
across the surface in tiny steps. diffrax can stop at an event (``diffrax.Event``) but not switch the
vector field there and go on, so a located switch would mean restarting the solve at every crossing;
dzsym's integrator locates every crossing and integrates the sliding phases with Filippov's field.

The peers are optional (``pip install "dzsym[peers]"``): a peer whose package does not import is
reported as skipped, with the reason, and the benchmark goes on without it. numbalsoda 0.3.4 (2022)
ships no wheel: pip builds it from source, which needs CMake and a Fortran compiler (``gfortran``).
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["PEERS", "Peer", "available", "prepare"]


@dataclass(frozen=True)
class Peer:
    """A peer solver: its label in the benchmark, the packages it needs and how it meets the switches."""

    label: str
    packages: tuple
    description: str
    switches: str


PEERS = (
    Peer("diffrax_tsit5", ("jax", "diffrax"),
         "diffrax Tsit5 + PID controller over sympy.lambdify(jax), jax.jit, float64, final state",
         "blind: no event location; steps rejected and shrunk at each crossing"),
    Peer("numbalsoda_lsoda", ("numba", "numbalsoda"),
         "numbalsoda LSODA over sympy.lambdify(math) compiled by numba (cfunc), final state",
         "blind: no event location; steps rejected and shrunk at each crossing"),
)


def available(peer: Peer) -> str | None:
    """``None`` if every package ``peer`` needs imports, else the reason it does not (one line)."""
    for package in peer.packages:
        try:
            importlib.import_module(package)
        except Exception as error:  # an optional peer: whatever stops its import is the reason it is skipped
            return f"{package} does not import ({type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''})"
    return None


def prepare(peer: Peer, loop, rhs, x0, p, t_final: float):
    """``run_at(rtol) -> (final state, stats)`` for ``peer`` on ``rhs`` (sympy expressions of the loop's time,
    states and parameters), compiled and warmed up; a failed solve returns NaNs.

    ``stats`` says how many steps the solver took (and for diffrax how many it rejected). The compile time
    is returned separately: ``(run_at, seconds to compile and warm up)``.
    """
    started = time.perf_counter()
    run_at = _diffrax(loop, rhs, x0, p, t_final) if peer.label == "diffrax_tsit5" else _numbalsoda(loop, rhs, x0, p,
                                                                                                     t_final)
    run_at(1e-4)  # compiled at the first call
    return run_at, time.perf_counter() - started


def _lambdified(loop, rhs, modules):
    import sympy as sp

    return sp.lambdify((loop.time, loop.states, loop.parameters), list(rhs), modules=modules)


def _diffrax(loop, rhs, x0, p, t_final):
    import diffrax
    import jax
    import jax.numpy as jnp

    # Double precision, as every other variant: JAX computes in float32 unless told (a global setting of
    # the benchmark's process, which uses JAX for nothing else).
    jax.config.update("jax_enable_x64", True)
    f = _lambdified(loop, rhs, [{"sat": lambda a: jnp.clip(a, -1.0, 1.0), "sign": jnp.sign}, "jax"])
    term = diffrax.ODETerm(lambda t, y, args: jnp.stack([jnp.asarray(v, dtype=jnp.float64) for v in f(t, y, args)]))
    solver = diffrax.Tsit5()
    max_steps = 2**21

    @jax.jit
    def solve(y0, q, rtol, atol):
        solution = diffrax.diffeqsolve(term, solver, t0=0.0, t1=t_final, dt0=None, y0=y0, args=q,
                                       stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
                                       saveat=diffrax.SaveAt(t1=True), max_steps=max_steps, throw=False)
        return (solution.ys[-1], solution.result == diffrax.RESULTS.successful, solution.stats["num_accepted_steps"],
                solution.stats["num_rejected_steps"])

    y0, q = jnp.asarray(x0, dtype=jnp.float64), jnp.asarray(p, dtype=jnp.float64)

    def run_at(rtol):
        final, ok, accepted, rejected = solve(y0, q, rtol, rtol / 100)
        final = np.asarray(jax.block_until_ready(final), dtype=float)
        stats = {"accepted_steps": int(accepted), "rejected_steps": int(rejected)}
        return (final if bool(ok) else np.full_like(final, np.nan)), stats
    return run_at


def _numbalsoda(loop, rhs, x0, p, t_final):
    import math

    import numba
    from numbalsoda import lsoda, lsoda_sig

    n, m = len(loop.states), len(p)

    @numba.njit
    def _sat(a):
        return min(1.0, max(-1.0, a))

    @numba.njit
    def _sign(a):
        return float((a > 0) - (a < 0))

    table = {"sat": _sat, "sign": _sign, "Abs": abs, "Max": max, "Min": min}
    f = numba.njit(_lambdified(loop, rhs, [table, "math"]))
    _ = math  # the lambdified code reads math's functions from its own namespace

    @numba.cfunc(lsoda_sig)
    def callback(t, u, du, data):
        y = numba.carray(u, (n,))
        q = numba.carray(data, (m,))
        values = f(t, y, q)
        for i in range(n):
            du[i] = values[i]

    address = callback.address
    u0, data = np.array(x0, dtype=np.float64), np.array(p, dtype=np.float64)
    t_eval = np.array([0.0, t_final])

    def run_at(rtol):
        usol, success = lsoda(address, u0, t_eval, data=data, rtol=rtol, atol=rtol / 100, mxstep=10**7)
        return (usol[-1].copy() if success else np.full(n, np.nan)), {}
    return run_at
