"""Code generation's settings in one frozen object: CasADi's CodeGenerator options, the compiler's
flags and the compile cache, beside the names every generated Function and file takes.

Every option is set explicitly and recorded in each manifest, so a change of CasADi's defaults
cannot change the generated code unnoticed.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from dzsym.errors import CodegenError

__all__ = ["CODEGEN_OPTIONS", "COMPILER_FLAGS", "CodegenConfig", "DEFAULT_CONFIG", "PRECISIONS", "c_basename",
           "case_folder", "default_cache_directory", "function_name", "precision_config"]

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

    @property
    def precision(self) -> str:
        """``"double"`` or ``"single"``: the C type of ``casadi_real`` (:data:`PRECISIONS`)."""
        real = self.options.get("casadi_real", "double")
        for name, c_type in PRECISIONS.items():
            if c_type == real:
                return name
        raise CodegenError(f"codegen option casadi_real={real!r} is neither of {sorted(PRECISIONS.values())}")


DEFAULT_CONFIG = CodegenConfig()

#: The precisions ``dzsym generate --precision`` writes, and the C type each gives ``casadi_real``.
PRECISIONS = {"double": "double", "single": "float"}


def precision_config(precision: str, config: CodegenConfig = DEFAULT_CONFIG) -> CodegenConfig:
    """``config`` with ``casadi_real`` of ``precision`` (``"double"`` or ``"single"``), every other option kept.

    Single precision is CasADi's own option: each intermediate is a ``float`` variable, so every
    operation is rounded to float32; the math library's functions (``sin``, ``exp``) are C's double ones
    applied to the float argument and rounded back (a target's ``sinf`` may differ in the last bit).
    """
    if precision not in PRECISIONS:
        raise CodegenError(f"--precision {precision!r} must be one of {', '.join(PRECISIONS)}")
    return replace(config, options={**config.options, "casadi_real": PRECISIONS[precision]})


def case_folder(case_name: str, config: CodegenConfig = DEFAULT_CONFIG) -> str:
    """The folder of a case's generated files: its name for double precision, ``<name>-float32`` for single,
    so that the single-precision C lies beside the double C and never replaces it."""
    return case_name if config.precision == "double" else f"{case_name}-float32"


def function_name(loop_name: str, kind: str) -> str:
    """The C identifier of a Function: ``<loop name>_<kind>``, non-identifier characters as ``_``."""
    name = _IDENTIFIER.sub("_", f"{loop_name}_{kind}")
    return f"f_{name}" if name[0].isdigit() else name


def c_basename(loop_name: str) -> str:
    """The stem of a loop's C files (also CasADi's prefix for the file's internal symbols)."""
    return function_name(loop_name, "codegen")[: -len("_codegen")]
