"""dzsym's trajectory Function (``LoopFunctions.trajectory``: a tower of calls of the RK4 step) as C.

:func:`compiled_trajectory` emits the whole trajectory Function (not only the step, as
:func:`dzsym.codegen.functions.compiled_loop_functions` does) with ``casadi.CodeGenerator`` and the
options of :data:`dzsym.codegen.emit.CODEGEN_OPTIONS`, compiles it with the flags of
:data:`dzsym.codegen.build.COMPILER_FLAGS` and loads it with ``casadi.external``: the repeated
steps then run in C, with no per-step call back into CasADi's virtual machine.
"""

from __future__ import annotations

import time

from dzsym.codegen.build import compile_function
from dzsym.codegen.config import CodegenConfig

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
        Cache folder (see :func:`dzsym.codegen.build.compile_function`); the library is keyed by the
        hash of the generated C and the flags.

    Returns
    -------
    (casadi.Function, float)
        The external Function ``(t0, x0, p, dt) -> (x_final, X)`` and the seconds spent generating and
        compiling (0 when the library was cached; the C is generated either way, to find it).
    """
    started = time.perf_counter()
    external, compile_seconds = compile_function(functions.trajectory(n_steps, decimation),
                                                 config=CodegenConfig(cache_directory=directory))
    return external, (time.perf_counter() - started if compile_seconds else 0.0)
