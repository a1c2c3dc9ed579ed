"""The hand-written C references (``reference/<loop>_rk4.c``): compiled at bench time, called via ctypes.

Each file exports ``dzref_run(t0, x0, p, dt, n_steps, decimation, x_final, X)`` (RK4, the state
after every ``decimation``-th step written to the columns of ``X`` unless ``X`` is NULL),
``dzref_n_states()``, ``dzref_n_parameters()`` and ``dzref_parameters()``, the parameter names in the
order the C indexes them; :func:`load_reference` checks that order against the closed loop's, so a
reordered derivation fails loudly instead of timing the wrong loop.
"""

from __future__ import annotations

import ctypes
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dzsym.codegen.build import COMPILER_FLAGS, compile_shared_library, verified
from dzsym.errors import CodegenError

__all__ = ["ReferenceLoop", "load_reference", "reference_source"]

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def reference_source(case) -> Path:
    """The hand-written C of a case's benchmark; :class:`CodegenError` if it declares none or it is missing."""
    if case.benchmark is None:
        raise CodegenError(
            f"case {case.name!r} declares no benchmark: dzsym bench compares a law's generated C with a "
            "hand-written C RK4 of the same loop; declare Case(benchmark=Benchmark(title, reference_c, "
            "speedup_target))"
        )
    source = Path(case.benchmark.reference_c)
    if not source.is_file():
        raise CodegenError(f"case {case.name!r}: the benchmark's reference C {source} does not exist")
    return source


def _pointer(array: np.ndarray):
    return array.ctypes.data_as(_DOUBLE_P)


@dataclass(frozen=True)
class ReferenceLoop:
    """A compiled hand-written RK4 of one closed loop.

    Parameters
    ----------
    name : str
        The closed loop's name.
    library : Path
        The shared library.
    n_states, n_parameters : int
    flags : tuple of str
        The compiler flags it was built with.
    """

    name: str
    library: Path
    n_states: int
    n_parameters: int
    flags: tuple
    _run: object

    def run(self, x0, p, *, t0: float = 0.0, dt: float, n_steps: int, decimation: int | None = None):
        """``(x_final, X)``: ``n_steps`` RK4 steps; ``X`` is ``n_states x (n_steps // decimation)``
        or ``None`` when ``decimation`` is ``None`` (final state only)."""
        x0 = np.ascontiguousarray(x0, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        if x0.shape != (self.n_states,) or p.shape != (self.n_parameters,):
            raise CodegenError(f"reference {self.name!r}: x0 has shape {x0.shape} and p {p.shape}; expected "
                               f"({self.n_states},) and ({self.n_parameters},)")
        x_final = np.empty(self.n_states)
        if decimation is None:
            self._run(t0, _pointer(x0), _pointer(p), dt, n_steps, n_steps, _pointer(x_final), None)
            return x_final, None
        samples = np.empty((n_steps // decimation, self.n_states))  # row j = column j of X
        self._run(t0, _pointer(x0), _pointer(p), dt, n_steps, decimation, _pointer(x_final), _pointer(samples))
        return x_final, samples.T


def load_reference(case, directory, *, flags=None) -> ReferenceLoop:
    """Compile a case's hand-written C into ``directory`` (cached by source and flags) and load it.

    Parameters
    ----------
    case : Case
        With a benchmark; the C was written for its loop, whose state count and parameter order are checked.
    directory : path-like
    flags : sequence of str, optional
        Compiler flags; :data:`dzsym.codegen.build.COMPILER_FLAGS` (``-O3 -fPIC -shared``) by default,
        the same as the generated code gets.

    Raises
    ------
    CodegenError
        No reference for the loop, a compiler failure, or a state count or parameter order that
        does not match ``loop``.
    """
    loop = case.require_loop("benchmarked")
    flags = tuple(COMPILER_FLAGS if flags is None else flags)
    source = reference_source(case)
    digest = hashlib.sha256(source.read_bytes() + " ".join(flags).encode()).hexdigest()[:16]
    library = Path(directory) / f"ref_{loop.name}-{digest}.so"
    if not verified(library):
        compile_shared_library(source, library, flags=flags)
    handle = ctypes.CDLL(str(library))
    run = handle.dzref_run
    run.argtypes = [ctypes.c_double, _DOUBLE_P, _DOUBLE_P, ctypes.c_double, ctypes.c_long, ctypes.c_long,
                    _DOUBLE_P, _DOUBLE_P]
    run.restype = ctypes.c_long
    n_states, n_parameters = handle.dzref_n_states(), handle.dzref_n_parameters()
    handle.dzref_parameters.restype = ctypes.c_char_p
    names = handle.dzref_parameters().decode().split()
    expected = [str(p) for p in loop.parameters]
    if n_states != len(loop.states) or names != expected or n_parameters != len(expected):
        raise CodegenError(f"{source.name} was written for {n_states} states and parameters {names}; closed loop "
                           f"{loop.name!r} has {len(loop.states)} states and parameters {expected}: update the C")
    return ReferenceLoop(loop.name, library, n_states, n_parameters, flags, run)
