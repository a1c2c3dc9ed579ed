"""Compile generated C into a shared library with the machine's C compiler.

The compiler is ``$CC`` if set, else the first of ``cc``, ``gcc``, ``clang`` on ``PATH``. It is run
through :func:`subprocess.run` with an argument list (never a shell string); a failure raises
:class:`~dzsym.errors.CodegenError` carrying the compiler's own stderr.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from dzsym.errors import CodegenError

__all__ = [
    "COMPILER_FLAGS",
    "CompilerNotFound",
    "build_shared_library",
    "compile_function",
    "compile_shared_library",
    "default_cache_directory",
    "find_c_compiler",
]

#: Flags for a position-independent, optimised shared library (IEEE semantics kept: no -ffast-math).
COMPILER_FLAGS = ("-O3", "-fPIC", "-shared")

_CANDIDATES = ("cc", "gcc", "clang")


class CompilerNotFound(CodegenError):
    """No C compiler on this machine: set ``CC`` or install one (``gcc``, ``clang``)."""


def find_c_compiler() -> str | None:
    """The path of the C compiler to use, or ``None`` when there is none.

    ``$CC`` wins when it names an executable; otherwise the first of ``cc``, ``gcc``, ``clang``
    found on ``PATH``.
    """
    from_environment = os.environ.get("CC", "").strip()
    if from_environment:
        found = shutil.which(from_environment)
        if found:
            return found
    for candidate in _CANDIDATES:
        found = shutil.which(candidate)
        if found:
            return found
    return None


def compile_shared_library(source, output, *, compiler: str | None = None, flags=COMPILER_FLAGS) -> Path:
    """Compile one C file into a shared library.

    Parameters
    ----------
    source : path-like
        The C file.
    output : path-like
        The library to write; written under a temporary name first and moved into place, so a
        concurrent reader never sees half a library.
    compiler : str, optional, keyword-only
        The compiler executable; :func:`find_c_compiler` by default.
    flags : sequence of str, keyword-only
        Compiler flags, :data:`COMPILER_FLAGS` by default.

    Returns
    -------
    Path
        ``output``.

    Raises
    ------
    CompilerNotFound
        If no compiler is given and none is found.
    CodegenError
        If the compiler exits with an error; the message holds its stderr.
    """
    compiler = compiler or find_c_compiler()
    if compiler is None:
        raise CompilerNotFound("no C compiler found (looked at $CC, then cc, gcc, clang on PATH)")
    source, output = Path(source), Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    partial = output.with_name(f".{output.name}.{os.getpid()}.partial")
    arguments = [compiler, *flags, str(source), "-o", str(partial), "-lm"]
    try:
        completed = subprocess.run(arguments, capture_output=True, text=True, check=False, timeout=900)
    except OSError as error:
        raise CodegenError(f"could not run the C compiler {compiler!r}: {error}") from error
    if completed.returncode != 0:
        partial.unlink(missing_ok=True)
        raise CodegenError(
            f"C compiler {compiler!r} failed (exit status {completed.returncode}) on {source}; "
            f"command: {' '.join(arguments)}\n{completed.stderr.strip()}"
        )
    os.replace(partial, output)
    return output


def default_cache_directory() -> Path:
    """``<tmp>/dzsym-codegen-<user id>``: where compiled libraries are kept between runs."""
    user = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    return Path(tempfile.gettempdir()) / f"dzsym-codegen-{user}"


def build_shared_library(functions, *, directory=None, compiler: str | None = None) -> Path:
    """Emit the C of a :class:`~dzsym.codegen.functions.LoopFunctions` and compile it (cached).

    Parameters
    ----------
    functions : LoopFunctions
    directory : path-like, optional, keyword-only
        The cache folder; :func:`default_cache_directory` by default. The library is
        ``<directory>/<loop name>-<hash>/<loop name>.so`` with the hash of the C source and the
        flags, so a library already built from the same source is reused.
    compiler : str, optional, keyword-only

    Returns
    -------
    Path
        The shared library.

    Raises
    ------
    CompilerNotFound, CodegenError
        See :func:`compile_shared_library`.
    """
    from dzsym.codegen.emit import c_basename, emit_c

    compiler = compiler or find_c_compiler()
    if compiler is None:
        raise CompilerNotFound("no C compiler found (looked at $CC, then cc, gcc, clang on PATH)")
    root = Path(directory) if directory is not None else default_cache_directory()
    root.mkdir(parents=True, exist_ok=True)
    basename = c_basename(functions.loop.name)
    with tempfile.TemporaryDirectory(dir=root, prefix=".staging-") as staging:
        c_file, _ = emit_c(functions, staging)
        digest = hashlib.sha256(c_file.read_bytes() + " ".join(COMPILER_FLAGS).encode()).hexdigest()[:16]
        target = root / f"{basename}-{digest}"
        library = target / f"{basename}.so"
        if library.exists():
            return library
        target.mkdir(parents=True, exist_ok=True)
        source = target / c_file.name
        if not source.exists():
            copying = source.with_name(f".{source.name}.{os.getpid()}.partial")
            shutil.copyfile(c_file, copying)
            os.replace(copying, source)
    return compile_shared_library(source, library, compiler=compiler)


def compile_function(function, *, directory=None, compiler: str | None = None):
    """One CasADi Function (and every Function it calls) as compiled C, loaded with ``casadi.external``.

    Parameters
    ----------
    function : casadi.Function
        An SX or MX Function, e.g. :meth:`LoopFunctions.trajectory
        <dzsym.codegen.functions.LoopFunctions.trajectory>` of in-memory Functions.
    directory : path-like, optional, keyword-only
        The cache folder, :func:`default_cache_directory` by default; the library is
        ``<directory>/<name>-<hash>.so``, the hash of the C source (emitted with
        :data:`dzsym.codegen.emit.CODEGEN_OPTIONS`) and the flags, so one built from the same C is reused.
    compiler : str, optional, keyword-only

    Returns
    -------
    (casadi.Function, float)
        The external Function, with the same name, inputs and outputs, and the seconds spent
        compiling (0 when the library was cached).

    Raises
    ------
    CompilerNotFound, CodegenError
        See :func:`compile_shared_library`.
    """
    import time

    import casadi

    from dzsym.codegen.emit import CODEGEN_OPTIONS

    root = Path(directory) if directory is not None else default_cache_directory()
    root.mkdir(parents=True, exist_ok=True)
    name = function.name()
    with tempfile.TemporaryDirectory(dir=root, prefix=".function-") as scratch:
        generator = casadi.CodeGenerator(f"{name}.c", dict(CODEGEN_OPTIONS))
        generator.add(function)
        generator.generate(f"{scratch}/")
        source = Path(scratch) / f"{name}.c"
        digest = hashlib.sha256(source.read_bytes() + " ".join(COMPILER_FLAGS).encode()).hexdigest()[:16]
        library = root / f"{name}-{digest}.so"
        seconds = 0.0
        if not library.exists():
            started = time.perf_counter()
            compile_shared_library(source, library, compiler=compiler)
            seconds = time.perf_counter() - started
    return casadi.external(name, str(library)), seconds
