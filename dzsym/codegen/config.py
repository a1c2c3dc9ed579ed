"""Code generation's settings in one frozen object: CasADi's CodeGenerator options, the compiler's
flags and the compile cache, beside the names every generated Function and file takes.

Every option is set explicitly and recorded in each manifest, so a change of CasADi's defaults
cannot change the generated code unnoticed.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["CODEGEN_OPTIONS", "COMPILER_FLAGS", "CodegenConfig", "DEFAULT_CONFIG", "c_basename",
           "default_cache_directory", "function_name"]

_IDENTIFIER = re.compile(r"[^0-9A-Za-z_]")

#: The CodeGenerator options.
CODEGEN_OPTIONS = {
    "verbose": False,
    "mex": False,
    "cpp": False,
    "main": False,
    "casadi_real": "double",
    "casadi_int": "long long int",
    "codegen_scalars": False,
    "with_header": True,
    "with_mem": False,
    "with_export": True,
    "with_import": False,
    "include_math": True,
    "avoid_stack": False,
    "indent": 2,
}

#: Flags for a position-independent, optimised shared library (IEEE semantics kept: no -ffast-math).
COMPILER_FLAGS = ("-O3", "-fPIC", "-shared")


def default_cache_directory() -> Path:
    """Where compiled libraries are kept between runs: the user's own cache folder.

    ``$DZSYM_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/dzsym/codegen`` (``~/.cache/dzsym/codegen``):
    private to the user, never a shared, predictable folder of the system's temporary directory,
    where another user could plant a library of the expected name.
    """
    explicit = os.environ.get("DZSYM_CACHE_DIR", "").strip()
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or str(Path.home() / ".cache")
    return Path(base) / "dzsym" / "codegen"


@dataclass(frozen=True)
class CodegenConfig:
    """How C is generated and compiled.

    Parameters
    ----------
    options : dict
        ``casadi.CodeGenerator`` options (:data:`CODEGEN_OPTIONS`).
    compiler_flags : tuple of str
        (:data:`COMPILER_FLAGS`).
    cache_directory : path-like, optional
        Where compiled libraries are cached (:func:`default_cache_directory` when ``None``).
    """

    options: dict = field(default_factory=lambda: dict(CODEGEN_OPTIONS))
    compiler_flags: tuple = COMPILER_FLAGS
    cache_directory: Path | None = None

    @property
    def cache(self) -> Path:
        return Path(self.cache_directory) if self.cache_directory is not None else default_cache_directory()


DEFAULT_CONFIG = CodegenConfig()


def function_name(loop_name: str, kind: str) -> str:
    """The C identifier of a Function: ``<loop name>_<kind>``, non-identifier characters as ``_``."""
    name = _IDENTIFIER.sub("_", f"{loop_name}_{kind}")
    return f"f_{name}" if name[0].isdigit() else name


def c_basename(loop_name: str) -> str:
    """The stem of a loop's C files (also CasADi's prefix for the file's internal symbols)."""
    return function_name(loop_name, "codegen")[: -len("_codegen")]
