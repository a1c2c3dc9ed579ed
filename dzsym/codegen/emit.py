"""Emit C (``casadi.CodeGenerator``), serialized Functions and a manifest for the bundled derivations.

``generated/<derivation>/`` holds, for each bundled derivation:

* ``<derivation>.c`` and ``<derivation>.h``: the C of the Functions of :data:`FUNCTION_KINDS`
  (``<derivation>_controller`` ... ``<derivation>_rk4_step``), each file opening with a
  "generated from ... do not edit" header;
* ``<derivation>.casadi``: the same Functions serialized (``casadi.FileSerializer``), in that order;
* ``manifest.json``: the hash of the closed loop's expressions, the CasADi version, the
  CodeGenerator options, each Function's inputs and outputs, and the hash of every file.

Generation is deterministic: nothing run-dependent (time, absolute path, host) is written, so
running it twice gives byte-identical files, and :func:`check` can diff a fresh generation
against the committed one.
"""

from __future__ import annotations

import filecmp
import hashlib
import importlib
import json
import shutil
import tempfile
from pathlib import Path

import casadi
import sympy as sp

from dzsym.codegen.functions import FUNCTION_KINDS, LoopFunctions, function_name, loop_functions

__all__ = [
    "default_root",
    "CODEGEN_OPTIONS",
    "MANIFEST_NAME",
    "c_basename",
    "check",
    "emit_c",
    "generate",
    "source_hash",
    "write_derivation",
]

#: The CodeGenerator options, every one set explicitly and recorded in each manifest.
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

MANIFEST_NAME = "manifest.json"

_MANIFEST_FORMAT = 1


def c_basename(loop_name: str) -> str:
    """The stem of a loop's C files (also CasADi's prefix for the file's internal symbols)."""
    return function_name(loop_name, "codegen")[: -len("_codegen")]


def source_hash(loop) -> str:
    """SHA-256 of the closed loop's expressions (``srepr``), the input of everything emitted.

    It covers the name, time, states, parameters, ``rhs``, outputs, laws, dead zone and projection;
    the numeric defaults are inputs of the generated code (``p``), not part of it.
    """
    parts = [
        loop.name,
        sp.srepr(loop.time),
        sp.srepr(tuple(loop.states)),
        sp.srepr(tuple(loop.parameters)),
        sp.srepr(tuple(loop.rhs)),
        sp.srepr(tuple(loop.outputs.items())),
        sp.srepr(tuple((part, tuple(laws.items())) for part, laws in loop.laws.items())),
        sp.srepr(loop.command),
        sp.srepr(loop.dead_zone),
        sp.srepr(tuple(loop.projection.items())),
    ]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _do_not_edit_header(origin: str, digest: str) -> str:
    return (
        f"/* Generated from {origin} by `dzsym generate` (dzsym.codegen.emit) with CasADi "
        f"{casadi.__version__}.\n"
        f" * Closed-loop expressions sha256: {digest}\n"
        " * DO NOT EDIT: change the derivation and run `dzsym generate` again. */\n"
    )


def emit_c(functions: LoopFunctions, directory, *, origin: str | None = None) -> tuple[Path, Path]:
    """Write ``<name>.c`` and ``<name>.h`` for the Functions of :data:`FUNCTION_KINDS`.

    Parameters
    ----------
    functions : LoopFunctions
    directory : path-like
        Created if missing.
    origin : str, optional, keyword-only
        What the header says the code was generated from; ``closed loop '<name>'`` by default.

    Returns
    -------
    (Path, Path)
        The C source and the header.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    loop = functions.loop
    basename = c_basename(loop.name)
    generator = casadi.CodeGenerator(f"{basename}.c", dict(CODEGEN_OPTIONS))
    for function in functions.functions().values():
        generator.add(function)
    with tempfile.TemporaryDirectory(dir=directory, prefix=".casadi-") as scratch:
        generator.generate(f"{scratch}/")
        header = _do_not_edit_header(origin or f"closed loop {loop.name!r}", source_hash(loop))
        written = []
        for suffix in (".c", ".h"):
            text = (Path(scratch) / f"{basename}{suffix}").read_text()
            target = directory / f"{basename}{suffix}"
            target.write_text(header + text)
            written.append(target)
    return written[0], written[1]


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_derivation(name: str, root) -> list[Path]:
    """Generate ``<root>/<name>/`` for the bundled derivation ``derivations.<name>``.

    Parameters
    ----------
    name : str
        A module of ``derivations`` with a ``closed_loop()`` function.
    root : path-like

    Returns
    -------
    list of Path
        The files written, the manifest last.
    """
    module = importlib.import_module(f"derivations.{name}")
    loop = module.closed_loop()
    functions = loop_functions(loop)
    directory = Path(root) / name
    directory.mkdir(parents=True, exist_ok=True)
    c_file, h_file = emit_c(functions, directory, origin=f"derivations/{name}.py (closed_loop())")
    serialized = directory / f"{c_basename(loop.name)}.casadi"
    serializer = casadi.FileSerializer(str(serialized))
    serializer.pack(list(functions.functions().values()))
    del serializer  # flushes and closes the file
    files = [c_file, h_file, serialized]
    manifest = {
        "format": _MANIFEST_FORMAT,
        "derivation": name,
        "generated_from": f"derivations/{name}.py (closed_loop())",
        "generated_by": "dzsym generate (dzsym.codegen.emit)",
        "source_sha256": source_hash(loop),
        "casadi_version": casadi.__version__,
        "codegen_options": CODEGEN_OPTIONS,
        "serialized_order": [kind for kind in FUNCTION_KINDS if kind in functions.functions()],
        "functions": {
            kind: {"name": f.name(), "inputs": f.name_in(), "outputs": f.name_out(),
                   "input_sizes": [f.numel_in(i) for i in range(f.n_in())],
                   "output_sizes": [f.numel_out(i) for i in range(f.n_out())]}
            for kind, f in functions.functions().items()
        },
        "states": [str(s) for s in loop.states],
        "parameters": [str(p) for p in loop.parameters],
        "output_names": list(functions.output_names),
        "files": {path.name: _file_sha256(path) for path in files},
    }
    manifest_path = directory / MANIFEST_NAME
    manifest_path.write_text(json.dumps(manifest, indent=2, sort_keys=False) + "\n")
    return [*files, manifest_path]


def _bundled() -> tuple:
    from derivations import BUNDLED

    return BUNDLED


def default_root() -> Path:
    """``generated/`` beside the bundled ``derivations`` package: the checkout's own, whatever the cwd."""
    import derivations

    return Path(derivations.__file__).resolve().parent.parent / "generated"


def generate(root="generated", names=None) -> list[Path]:
    """Write ``<root>/<name>/`` for each bundled derivation (``derivations.BUNDLED`` by default).

    Folders of ``root`` are replaced whole, so a file no longer generated does not linger.

    Returns
    -------
    list of Path
        Every file written.
    """
    root = Path(root)
    written = []
    for name in names or _bundled():
        directory = root / name
        if directory.exists():
            shutil.rmtree(directory)
        written.extend(write_derivation(name, root))
    return written


def check(root="generated", names=None) -> list[str]:
    """Regenerate into a temporary folder and compare with ``root``.

    Returns
    -------
    list of str
        The stale files as ``<name>/<file>`` with why (``differs``, ``missing``, ``not generated``);
        empty when ``root`` is up to date.
    """
    root = Path(root)
    stale = []
    with tempfile.TemporaryDirectory(prefix="dzsym-generate-check-") as fresh:
        for name in names or _bundled():
            write_derivation(name, fresh)
            expected_dir, actual_dir = Path(fresh) / name, root / name
            expected = {p.name for p in expected_dir.iterdir()}
            actual = {p.name for p in actual_dir.iterdir()} if actual_dir.is_dir() else set()
            for file in sorted(expected | actual):
                label = f"{name}/{file}"
                if file not in actual:
                    stale.append(f"{label} (missing)")
                elif file not in expected:
                    stale.append(f"{label} (not generated: remove it)")
                elif not filecmp.cmp(expected_dir / file, actual_dir / file, shallow=False):
                    stale.append(f"{label} (differs)")
    return stale
