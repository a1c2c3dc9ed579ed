"""The controller's Functions compiled in single precision (``casadi_real`` = ``float``) and called from Python.

``casadi.external`` loads only libraries built with ``casadi_real`` = ``double`` (its calling convention
passes ``double`` arrays), so the float32 library is called through :mod:`ctypes` with ``float``
arrays: exactly the C a float32 target runs, the inputs rounded to float32 on the way in and the
outputs widened to float64 on the way out.

Only the controller's side of the loop is built this way (:data:`CONTROLLER_KINDS`: the command, the
observer and the update laws); the plant stays in double, as the physical plant has no rounding.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

import numpy as np

from dzsym.codegen.build import build_shared_library
from dzsym.codegen.config import DEFAULT_CONFIG, CodegenConfig, c_basename, precision_config
from dzsym.codegen.functions import loop_functions
from dzsym.errors import CodegenError

__all__ = ["CONTROLLER_KINDS", "SingleFunction", "single_precision_functions"]

#: The Functions a controller on its target evaluates: what :func:`single_precision_functions` builds.
CONTROLLER_KINDS = ("controller", "observer", "adaptation")

_INT = ctypes.c_longlong  # casadi_int of CODEGEN_OPTIONS ("long long int")
_REAL = ctypes.c_float
_LOADED: dict = {}


@dataclass(frozen=True)
class SingleFunction:
    """One generated Function of a float32 library, called with float32 arrays.

    Parameters
    ----------
    name : str
        Its C name (``wang2004_controller``).
    input_sizes, output_sizes : tuple of int
        Entries of each (dense) input and output.
    library : ctypes.CDLL
    """

    name: str
    input_sizes: tuple
    output_sizes: tuple
    library: object = field(repr=False)

    def __call__(self, *args) -> tuple:
        """The outputs (float64 arrays, the float32 values widened) for float32-rounded ``args``."""
        if len(args) != len(self.input_sizes):
            raise CodegenError(f"{self.name} takes {len(self.input_sizes)} inputs; got {len(args)}")
        inputs = []
        for i, (value, size) in enumerate(zip(args, self.input_sizes)):
            array = np.ascontiguousarray(np.asarray(value, dtype=np.float32).ravel())
            if array.size == 1 and size > 1:
                array = np.full(size, array[0], dtype=np.float32)
            if array.size != size:
                raise CodegenError(f"{self.name}: input {i} has {array.size} entries; expected {size}")
            inputs.append(array)
        outputs = [np.empty(size, dtype=np.float32) for size in self.output_sizes]
        sizes = [_INT() for _ in range(4)]
        getattr(self.library, f"{self.name}_work")(*(ctypes.byref(s) for s in sizes))
        n_arg, n_res, n_iw, n_w = (max(int(s.value), 1) for s in sizes)
        arg = (ctypes.POINTER(_REAL) * n_arg)(*(a.ctypes.data_as(ctypes.POINTER(_REAL)) for a in inputs))
        res = (ctypes.POINTER(_REAL) * n_res)(*(o.ctypes.data_as(ctypes.POINTER(_REAL)) for o in outputs))
        iw, w = (_INT * n_iw)(), (_REAL * n_w)()
        status = getattr(self.library, self.name)(arg, res, iw, w, 0)
        if status != 0:
            raise CodegenError(f"{self.name} (float32) failed (return code {status})")
        return tuple(o.astype(np.float64) for o in outputs)

    def bound(self, inputs, outputs):
        """A call without arguments on fixed float32 arrays: ``inputs`` read, ``outputs`` written at each call.

        What a loop that calls the Function at every sample uses: the pointers and the work arrays are
        made once, so a call costs the C and one :mod:`ctypes` crossing.
        """
        for label, arrays, sizes in (("input", inputs, self.input_sizes), ("output", outputs, self.output_sizes)):
            if len(arrays) != len(sizes) or any(a.dtype != np.float32 or a.size != n or not a.flags.c_contiguous
                                                for a, n in zip(arrays, sizes)):
                raise CodegenError(f"{self.name}: {label}s must be contiguous float32 arrays of sizes {sizes}")
        sizes = [_INT() for _ in range(4)]
        getattr(self.library, f"{self.name}_work")(*(ctypes.byref(s) for s in sizes))
        n_arg, n_res, n_iw, n_w = (max(int(s.value), 1) for s in sizes)
        arg = (ctypes.POINTER(_REAL) * max(n_arg, len(inputs)))(
            *(a.ctypes.data_as(ctypes.POINTER(_REAL)) for a in inputs))
        res = (ctypes.POINTER(_REAL) * max(n_res, len(outputs)))(
            *(o.ctypes.data_as(ctypes.POINTER(_REAL)) for o in outputs))
        iw, w = (_INT * n_iw)(), (_REAL * n_w)()
        entry, name = getattr(self.library, self.name), self.name
        keep = (inputs, outputs)  # the arrays the pointers point into live as long as the call

        def call():
            status = entry(arg, res, iw, w, 0)
            if status != 0:
                raise CodegenError(f"{name} (float32) failed (return code {status}; {len(keep)} arrays)")
        return call


def single_precision_functions(loop, *, config: CodegenConfig = DEFAULT_CONFIG) -> dict:
    """``{kind: SingleFunction}`` of :data:`CONTROLLER_KINDS` the loop has, compiled from float32 C (cached).

    Parameters
    ----------
    loop : ClosedLoop
    config : CodegenConfig, keyword-only
        Its cache folder and flags; ``casadi_real`` is set to ``float``.

    Raises
    ------
    CompilerNotFound
        Without a C compiler (float32 C has no in-memory stand-in: CasADi evaluates in double).
    CodegenError
        If the compiler fails.
    """
    single = precision_config("single", config)
    functions = {kind: f for kind, f in loop_functions(loop).functions().items() if kind in CONTROLLER_KINDS}
    library_path = build_shared_library(list(functions.values()), f"{c_basename(loop.name)}_float32", config=single)
    key = str(library_path)
    if key not in _LOADED:
        _LOADED[key] = ctypes.CDLL(key)
    library = _LOADED[key]
    built = {}
    for kind, f in functions.items():
        entry = getattr(library, f.name())
        entry.restype = ctypes.c_int
        built[kind] = SingleFunction(f.name(), tuple(f.numel_in(i) for i in range(f.n_in())),
                                     tuple(f.numel_out(i) for i in range(f.n_out())), library)
    return built

