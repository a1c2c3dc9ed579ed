"""Code generation: sympy to CasADi, named Functions, C emission and compilation.

The public names are imported lazily (CasADi is heavy): ``from dzsym.codegen import loop_functions``
loads it on first use, so ``import dzsym`` stays quick.
"""

from __future__ import annotations

import importlib

__all__ = [
    "CasadiTranslator",
    "LoopFunctions",
    "check",
    "compile_shared_library",
    "compiled_loop_functions",
    "find_c_compiler",
    "generate",
    "loop_functions",
    "to_casadi",
]

_HOMES = {
    "CasadiTranslator": "dzsym.codegen.to_casadi",
    "to_casadi": "dzsym.codegen.to_casadi",
    "LoopFunctions": "dzsym.codegen.functions",
    "loop_functions": "dzsym.codegen.functions",
    "compiled_loop_functions": "dzsym.codegen.functions",
    "generate": "dzsym.codegen.emit",
    "check": "dzsym.codegen.emit",
    "compile_shared_library": "dzsym.codegen.build",
    "find_c_compiler": "dzsym.codegen.build",
}


def __getattr__(name):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'dzsym.codegen' has no attribute {name!r}")
    return getattr(importlib.import_module(home), name)


def __dir__():
    return sorted(__all__)
