"""dzsym's trajectory Function (``LoopFunctions.trajectory``: fold + mapaccum of the RK4 step) as C.

:func:`compiled_trajectory` emits the whole trajectory Function (not only the step, as
:func:`dzsym.codegen.functions.compiled_loop_functions` does) with ``casadi.CodeGenerator`` and the
options of :data:`dzsym.codegen.emit.CODEGEN_OPTIONS`, compiles it with the flags of
:data:`dzsym.codegen.build.COMPILER_FLAGS` and loads it with ``casadi.external``: the fold and
mapaccum loops then run in C, with no per-step call back into CasADi's virtual machine.
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

import casadi

__all__ = ["compiled_trajectory"]


def compiled_trajectory(functions, n_steps: int, decimation: int, directory):
    """``functions.trajectory(n_steps, decimation)`` as compiled C, via ``casadi.external``.

    Parameters
    ----------
    functions : LoopFunctions
        In-memory Functions (:func:`dzsym.codegen.functions.loop_functions`).
    n_steps, decimation : int
        As for :meth:`LoopFunctions.trajectory`; ``decimation == n_steps`` keeps the final state only.
    directory : path-like
        Cache folder; the library is ``<name>-<hash>.so``, the hash of the closed loop's expressions,
        ``n_steps``, ``decimation``, the CasADi version, the CodeGenerator options and the flags.

    Returns
    -------
    (casadi.Function, float)
        The external Function ``(t0, x0, p, dt) -> (x_final, X)`` and the seconds spent generating and
        compiling (0 when the library was cached).
    """
    import time

    from dzsym.codegen.build import COMPILER_FLAGS, compile_shared_library
    from dzsym.codegen.emit import CODEGEN_OPTIONS, source_hash

    started = time.perf_counter()
    trajectory = functions.trajectory(n_steps, decimation)
    name = trajectory.name()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    # Keyed by what determines the C, so a cached library is found without generating it again.
    key = repr((source_hash(functions.loop), n_steps, decimation, casadi.__version__,
                sorted(CODEGEN_OPTIONS.items()), COMPILER_FLAGS))
    library = directory / f"{name}-{hashlib.sha256(key.encode()).hexdigest()[:16]}.so"
    if library.exists():
        return casadi.external(name, str(library)), 0.0
    with tempfile.TemporaryDirectory(dir=directory, prefix=".bench-") as scratch:
        generator = casadi.CodeGenerator(f"{name}.c", dict(CODEGEN_OPTIONS))
        generator.add(trajectory)
        generator.generate(f"{scratch}/")
        compile_shared_library(Path(scratch) / f"{name}.c", library)
    return casadi.external(name, str(library)), time.perf_counter() - started
