"""The work of one chunk of a sweep, wherever it runs: in this process or in a Dask worker.

A chunk is a list of draw indices. Draw ``i`` of seed ``S`` comes from its own generator,
``numpy.random.default_rng([S, i])`` (:func:`dzsym.sweep.local.random_draw` on it), so a draw is the
same whichever chunk holds it and whichever process runs it: a sweep in this process, on one
worker or on ten gives the same rows.

A worker receives the case once, pickled (``cloudpickle``, so a law from a user's file travels
too), keeps it with its compiled adaptive integrator for every later chunk (:func:`prepared`), and
compiles that C once: the compile cache (:mod:`dzsym.codegen.build`, keyed by the hash of the C)
builds the library where it is missing and reuses it where workers share a machine. Each draw is
one watched adaptive run (:func:`~dzsym.testing.properties.check_draw` without the finer pair, as
the rows always were: a single run, every failure ``violated``). A worker without a C compiler (or
whose compiler fails) says so in each chunk's result and runs RK4 at the sweep's ``dt`` in memory.

A draw whose simulation blows up is a row with verdict ``blow-up`` and the time and signal of the
blow-up, never an error of the chunk.
"""

from __future__ import annotations

import hashlib
import re
import sys
import time
import warnings
from dataclasses import dataclass, replace

import cloudpickle
import numpy as np
import pyarrow as pa

import dzsym
from dzsym.codegen.build import find_c_compiler
from dzsym.codegen.emit import source_hash
from dzsym.errors import CodegenError, SimulationError
from dzsym.simulate.integrate import adaptive_for
from dzsym.sweep.local import random_draw
from dzsym.sweep.store import row_schema
from dzsym.testing.properties import check_draw
from dzsym.testing.running import watch_for

__all__ = [
    "ChunkResult",
    "Prepared",
    "SweepSpec",
    "case_payload",
    "payload_spec",
    "draw_rng",
    "prepared",
    "rows_table",
    "run_chunk",
    "run_draws",
    "worker_name",
]

#: ``(key, compiler) -> Prepared`` in this process: one unpickled case and one compile per worker.
_PREPARED: dict = {}
_BLOWUP = re.compile(r"signal '(?P<signal>[^']+)'.* at t = (?P<time>[-+0-9.eE]+) s")
_AFTER = re.compile(r"after t = (?P<time>[-+0-9.eE]+) s")


def draw_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of draw ``index`` of seed ``seed``: its own, whatever ran before it."""
    return np.random.default_rng([int(seed), int(index)])


@dataclass(frozen=True)
class SweepSpec:
    """What every draw of a sweep shares: seed, horizon, step, preset, and the columns of its rows."""

    seed: int
    t_final: float
    dt: float
    preset: str | None
    parameters: tuple
    initial_state: tuple
    properties: tuple
    source_hash: str
    version: str = dzsym.__version__
    #: The source hash of the case as a worker unpickles it (:func:`payload_spec`), which the chunks check.
    #: It can differ from ``source_hash`` (the live case's, which the rows and the store carry): sympy
    #: re-evaluates an expression it rebuilds from a pickle, and ``Abs(1/m_r)`` in theorem 1's outputs
    #: comes back as ``1/Abs(m_r)``.
    payload_hash: str | None = None


@dataclass(frozen=True)
class Prepared:
    """A case with the integrator a worker runs it with (``functions``: the compiled adaptive integrator,
    or None: RK4 in memory), and whether it is compiled C."""

    case: object
    functions: object
    compiled: bool
    note: str
    source_hash: str


@dataclass(frozen=True)
class ChunkResult:
    """One chunk's rows (an Arrow table of :func:`dzsym.sweep.store.row_schema`) and where they ran."""

    chunk: int
    table: pa.Table
    worker: str
    compiled: bool
    note: str
    seconds: float


def case_payload(case) -> tuple:
    """``(key, bytes)``: the case pickled for workers, and the key they keep it under."""
    payload = cloudpickle.dumps(case)
    return hashlib.sha256(payload).hexdigest()[:20], payload


def payload_spec(spec: SweepSpec, payload: bytes) -> SweepSpec:
    """``spec`` with the source hash a worker computes from ``payload`` (:attr:`SweepSpec.payload_hash`)."""
    return replace(spec, payload_hash=source_hash(cloudpickle.loads(payload).require_loop("swept")))


def worker_name() -> str:
    """The Dask worker's address, or ``this process`` outside a worker."""
    if "distributed" not in sys.modules:  # not a Dask worker (and Dask not imported for nothing)
        return "this process"
    from distributed import get_worker  # Dask is imported when a sweep uses it

    try:
        return str(get_worker().address)
    except ValueError:
        return "this process"


def prepared(case_or_payload, key=None) -> Prepared:
    """The case (a Case, or the bytes of :func:`case_payload`) with its integrator, built once per process.

    The compiled adaptive integrator (watching the case's claims) when a compiler is found and works;
    otherwise RK4 in memory, and ``note`` says why.
    """
    compiler = find_c_compiler()
    cache_key = (key if key is not None else id(case_or_payload), compiler)
    hit = _PREPARED.get(cache_key)
    if hit is not None and (key is not None or hit[0] is case_or_payload):
        return hit[1]
    case = cloudpickle.loads(case_or_payload) if isinstance(case_or_payload, bytes) else case_or_payload
    loop = case.require_loop("swept")
    note = ""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        try:  # (adaptive_for caches by loop: a compiler gone since an earlier build is asked about here)
            functions = adaptive_for(loop, watch=watch_for(case, case.properties)) if compiler is not None else None
            if compiler is None:
                note = "no C compiler found (looked at $CC, then cc, gcc, clang on PATH): ran RK4 in memory"
        except CodegenError as error:
            functions = None
            note = f"compiling failed ({str(error).splitlines()[0]}): ran RK4 in memory"
    compiled = functions is not None
    if not compiled and not note:
        reasons = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
        note = reasons[0] if reasons else "ran RK4 in memory"
    found = Prepared(case, functions, compiled, note, source_hash(loop))
    _PREPARED[cache_key] = (case_or_payload, found)
    return found


def _blowup(message: str) -> tuple:
    match = _BLOWUP.search(message)
    if match:
        return float(match.group("time")), match.group("signal")
    match = _AFTER.search(message)
    return (float(match.group("time")) if match else float("nan")), None


def run_draws(ready: Prepared, spec: SweepSpec, chunk: int, indices, *, worker: str):
    """Yield one row (a dict of :func:`~dzsym.sweep.store.row_schema`'s columns) per draw index."""
    case = ready.case
    for index in indices:
        draw = random_draw(case, draw_rng(spec.seed, index), int(index), preset=spec.preset)
        row = {"draw": int(index), "seed": spec.seed, "chunk": chunk}
        row.update({f"set_{k}": float(draw.parameters[k]) for k in spec.parameters})
        row.update({f"init_{k}": float(draw.initial_state[k]) for k in spec.initial_state})
        started = time.perf_counter()
        try:
            results = check_draw(case, parameters=draw.parameters, initial_state=draw.initial_state,
                                 t_final=spec.t_final, dt=None if ready.compiled else spec.dt, pair=False,
                                 compiled=ready.compiled).results
        except SimulationError as error:
            when, signal = _blowup(str(error))
            row.update(verdict="blow-up", blowup_time=when, blowup_signal=signal, error=str(error))
        else:
            for name, result in results.items():
                row.update({f"margin_{name}": result.margin, f"measured_{name}": result.measured,
                            f"allowed_{name}": result.allowed, f"holds_{name}": bool(result.holds)})
            row["verdict"] = "pass" if all(r.holds for r in results.values()) else "FAIL"
        row.update(wall_seconds=time.perf_counter() - started, worker=worker, compiled=ready.compiled,
                   dzsym_version=spec.version, source_hash=spec.source_hash)
        yield row


def rows_table(rows, spec: SweepSpec) -> pa.Table:
    """The rows of :func:`run_draws` as an Arrow table (absent columns null)."""
    schema = row_schema(spec.parameters, spec.initial_state, spec.properties)
    return pa.Table.from_pylist(list(rows), schema=schema)


def run_chunk(payload, key: str, spec: SweepSpec, chunk: int, indices) -> ChunkResult:
    """A Dask task: the draws ``indices`` of chunk ``chunk``, on the case of ``payload`` (see the module)."""
    started = time.perf_counter()
    ready = prepared(payload, key)
    expected = spec.payload_hash if isinstance(payload, bytes) and spec.payload_hash else spec.source_hash
    if ready.source_hash != expected:  # a stale pickle must never write rows
        raise CodegenError(f"the case received has source hash {ready.source_hash[:12]}, not {expected[:12]}")
    worker = worker_name()
    table = rows_table(run_draws(ready, spec, chunk, indices, worker=worker), spec)
    return ChunkResult(chunk, table, worker, ready.compiled, ready.note, time.perf_counter() - started)
