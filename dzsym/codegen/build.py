"""Compile generated C into a shared library with the machine's C compiler.

The compiler is ``$CC`` if set, else the first of ``cc``, ``gcc``, ``clang`` on ``PATH``. It is run
through :func:`subprocess.run` with an argument list (never a shell string); a failure raises
:class:`~dzsym.errors.CodegenError` carrying the compiler's own stderr.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import casadi

from dzsym.codegen.config import COMPILER_FLAGS, DEFAULT_CONFIG, CodegenConfig, default_cache_directory
from dzsym.errors import CodegenError, CompilerNotFound

__all__ = [
    "COMPILER_FLAGS",
    "CompilerNotFound",
    "build_shared_library",
    "cache_folder",
    "compile_function",
    "compile_shared_library",
    "default_cache_directory",
    "find_c_compiler",
    "keep_copy",
    "source_digest",
    "verified",
    "write_c",
]

_CANDIDATES = ("cc", "gcc", "clang")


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


def compile_shared_library(source, output, *, compiler: str | None = None, flags=COMPILER_FLAGS,
                           source_sha256: str | None = None) -> Path:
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
    source_sha256 : str, optional, keyword-only
        The digest of the C the library is built from, recorded beside it (:func:`verified`); by
        default the SHA-256 of ``source`` (give it when ``source`` includes other files).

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
    _record_digest(output, source_digest(source.read_bytes()) if source_sha256 is None else source_sha256)
    return output


def _sidecar(library: Path) -> Path:
    return library.with_name(library.name + ".sha256")


def source_digest(text) -> str:
    """The SHA-256 of a C source (``bytes`` or ``str``), as recorded beside the library built from it."""
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


def _record_digest(library: Path, source_sha256: str) -> None:
    # Two digests: the library's bytes (a damaged library is rebuilt) and the C it was built from (a
    # library built from C other than what dzsym generates now, an edited copy, is never loaded).
    digest = hashlib.sha256(library.read_bytes()).hexdigest()
    partial = _sidecar(library).with_name(f".{_sidecar(library).name}.{os.getpid()}.partial")
    partial.write_text(f"{digest} {source_sha256}\n")
    os.replace(partial, _sidecar(library))


def verified(library, source_sha256: str | None = None) -> bool:
    """Whether a cached library is the one dzsym compiled: present, with a digest that matches its bytes
    and, given ``source_sha256`` (:func:`source_digest` of the C generated now), built from that C.

    A truncated, damaged or foreign library (no digest, or another one), or one built from other C (an
    edited cached copy, or a digest file of an older dzsym that did not record the C), is not loaded:
    it is rebuilt.
    """
    library = Path(library)
    try:
        recorded = _sidecar(library).read_text().split()
        if hashlib.sha256(library.read_bytes()).hexdigest() != recorded[0]:
            return False
    except (OSError, IndexError):
        return False
    return source_sha256 is None or recorded[1:] == [source_sha256]


def _private(folder: Path) -> Path:
    """The cache folder, made readable and writable by its owner only when dzsym creates it."""
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    return folder


_USABLE: dict = {}


def cache_folder(config: CodegenConfig = DEFAULT_CONFIG) -> Path:
    """The folder compiled libraries go to: ``config.cache``, or, when it cannot be used, a private
    temporary folder for this process (removed at exit), said once in a :class:`RuntimeWarning`.

    Unusable means it cannot be made a folder dzsym can write a file in: a regular file stands where
    it or a parent should be, it is read-only, or it lies on a file system that refuses files (/proc).
    Each folder is probed once per process.
    """
    wanted = config.cache
    found = _USABLE.get(wanted)
    if found is not None:
        return found
    try:
        _private(wanted)
        handle, probe = tempfile.mkstemp(dir=wanted, prefix=".probe-")
        os.close(handle)
        os.unlink(probe)
        found = wanted
    except OSError as error:
        found = Path(tempfile.mkdtemp(prefix="dzsym-codegen-"))
        atexit.register(shutil.rmtree, found, ignore_errors=True)
        reason = ("a file stands where a folder should" if isinstance(error, (FileExistsError, NotADirectoryError))
                  else error.strerror or type(error).__name__)
        warnings.warn(f"the compile cache folder {str(wanted)!r} cannot be used ({reason}); compiling into "
                      f"{str(found)!r} for this run (set DZSYM_CACHE_DIR to a folder you can write)",
                      RuntimeWarning, stacklevel=2)
    _USABLE[wanted] = found
    return found


def keep_copy(fresh: Path, copy: Path) -> None:
    """The cached copy of a C file, for readers: written, or repaired when it differs from ``fresh``."""
    text = fresh.read_bytes()
    try:
        if copy.read_bytes() == text:
            return
    except OSError:
        pass
    partial = copy.with_name(f".{copy.name}.{os.getpid()}.partial")
    partial.write_bytes(text)
    os.replace(partial, copy)


def write_c(functions, basename: str, directory, *, config: CodegenConfig = DEFAULT_CONFIG) -> tuple[Path, Path]:
    """CasADi's C for ``functions`` (and every Function they call) as ``<directory>/<basename>.c`` and ``.h``.

    The CodeGenerator runs with ``config.options``, every one set explicitly.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    generator = casadi.CodeGenerator(f"{basename}.c", dict(config.options))
    for function in functions:
        generator.add(function)
    generator.generate(f"{directory}/")
    return directory / f"{basename}.c", directory / f"{basename}.h"


def _digest(source: Path, config: CodegenConfig) -> str:
    return hashlib.sha256(source.read_bytes() + " ".join(config.compiler_flags).encode()).hexdigest()[:16]


def build_shared_library(functions, basename: str, *, config: CodegenConfig = DEFAULT_CONFIG,
                         compiler: str | None = None) -> Path:
    """Generate the C of ``functions`` and compile it into a shared library (cached).

    Parameters
    ----------
    functions : sequence of casadi.Function
    basename : str
        The library's file stem (:func:`dzsym.codegen.config.c_basename` of the loop).
    config : CodegenConfig, keyword-only
        The library is ``<config.cache>/<basename>-<hash>/<basename>.so`` with the hash of the C
        source and the flags, so a library already built from the same source is reused.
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
    compiler = compiler or find_c_compiler()
    if compiler is None:
        raise CompilerNotFound("no C compiler found (looked at $CC, then cc, gcc, clang on PATH)")
    root = cache_folder(config)
    with tempfile.TemporaryDirectory(dir=root, prefix=".staging-") as staging:
        c_file, _ = write_c(functions, basename, staging, config=config)
        digest = source_digest(c_file.read_bytes())
        target = root / f"{basename}-{_digest(c_file, config)}"
        library = target / f"{basename}.so"
        target.mkdir(parents=True, exist_ok=True)
        # The library is built from the C generated now, never from the cached copy (which may have
        # been edited or damaged since; it is repaired here, for whoever reads it).
        keep_copy(c_file, target / c_file.name)
        if verified(library, digest):
            return library
        return compile_shared_library(c_file, library, compiler=compiler, flags=config.compiler_flags,
                                      source_sha256=digest)


def compile_function(function, *, config: CodegenConfig = DEFAULT_CONFIG, compiler: str | None = None):
    """One CasADi Function (and every Function it calls) as compiled C, loaded with ``casadi.external``.

    Parameters
    ----------
    function : casadi.Function
        An SX or MX Function, e.g. :meth:`LoopFunctions.trajectory
        <dzsym.codegen.functions.LoopFunctions.trajectory>` of in-memory Functions.
    config : CodegenConfig, keyword-only
        The library is ``<config.cache>/<name>-<hash>.so``, the hash of the C source and the
        flags, so one built from the same C is reused.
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
    root = cache_folder(config)
    name = function.name()
    with tempfile.TemporaryDirectory(dir=root, prefix=".function-") as scratch:
        source, _ = write_c([function], name, scratch, config=config)
        library = root / f"{name}-{_digest(source, config)}.so"
        seconds = 0.0
        if not verified(library, source_digest(source.read_bytes())):
            started = time.perf_counter()
            compile_shared_library(source, library, compiler=compiler, flags=config.compiler_flags)
            seconds = time.perf_counter() - started
    return casadi.external(name, str(library)), seconds
