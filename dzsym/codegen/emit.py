"""Emit C (``casadi.CodeGenerator``), serialized Functions and a manifest for a case's closed loop.

``<root>/<case>/`` holds, for each case (the bundled ones in the checkout's ``generated/``):

* ``<case>.c`` and ``<case>.h``: the C of the Functions of :data:`FUNCTION_KINDS`
  (``<case>_controller`` ... ``<case>_rk4_step``) and, where the declaration bounds every unknown it
  reads, the runtime monitor's (``<case>_monitor_start``, ``<case>_monitor``:
  :mod:`dzsym.codegen.monitor`), each file opening with a "generated from ... do not edit" header;
* ``<case>.casadi``: the same Functions serialized (``casadi.FileSerializer``), in that order;
* ``manifest.json``: the hash of the closed loop's expressions, dzsym's and CasADi's versions, the
  CodeGenerator options, each Function's inputs and outputs, the monitor's conditions and box (or why
  it is not built), and the hash of every file.

Generation is deterministic: nothing run-dependent (time, absolute path, host) is written, so
running it twice gives byte-identical files, and :func:`check` can diff a fresh generation
against the committed one.
"""

from __future__ import annotations

import filecmp
import hashlib
import json
import shutil
import tempfile
from pathlib import Path

import casadi
import sympy as sp

from dzsym import __version__
from dzsym.codegen.build import write_c
from dzsym.codegen.config import CODEGEN_OPTIONS, DEFAULT_CONFIG, CodegenConfig, c_basename, case_folder
from dzsym.codegen.functions import FUNCTION_KINDS, LoopFunctions, loop_functions
from dzsym.codegen.monitor import monitor_functions
from dzsym.errors import ModelError
from dzsym.files import exclusive_lock, inside, install_files

__all__ = [
    "CODEGEN_OPTIONS",
    "MANIFEST_NAME",
    "c_basename",
    "check",
    "emit_c",
    "generate",
    "source_hash",
    "write_case",
]

MANIFEST_NAME = "manifest.json"
#: Held while a generation installs its files, so that two generations at once take turns.
LOCK_NAME = ".dzsym-generate.lock"

_MANIFEST_FORMAT = 1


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


def emit_c(functions: LoopFunctions, directory, *, origin: str | None = None,
           config: CodegenConfig = DEFAULT_CONFIG, extra=()) -> tuple[Path, Path]:
    """Write ``<name>.c`` and ``<name>.h`` for the Functions of :data:`FUNCTION_KINDS` (and ``extra`` ones).

    Parameters
    ----------
    functions : LoopFunctions
    directory : path-like
        Created if missing.
    origin : str, optional, keyword-only
        What the header says the code was generated from; ``closed loop '<name>'`` by default.
    config : CodegenConfig, keyword-only
    extra : sequence of casadi.Function, keyword-only
        Further Functions in the same C (the runtime monitor's).

    Returns
    -------
    (Path, Path)
        The C source and the header.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    loop = functions.loop
    basename = c_basename(loop.name)
    with tempfile.TemporaryDirectory(dir=directory, prefix=".casadi-") as scratch:
        sources = write_c([*functions.functions().values(), *extra], basename, scratch, config=config)
        header = _do_not_edit_header(origin or f"closed loop {loop.name!r}", source_hash(loop))
        written = []
        for source in sources:
            target = directory / source.name
            target.write_text(header + source.read_text())
            written.append(target)
    return written[0], written[1]


def _signature(f) -> dict:
    return {"name": f.name(), "inputs": f.name_in(), "outputs": f.name_out(),
            "input_sizes": [f.numel_in(i) for i in range(f.n_in())],
            "output_sizes": [f.numel_out(i) for i in range(f.n_out())]}


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_case(case, root, *, config: CodegenConfig = DEFAULT_CONFIG) -> list[Path]:
    """Generate ``<root>/<case name>/`` for a case's closed loop (``<case name>-float32/`` in single precision).

    Parameters
    ----------
    case : dzsym.derive.case.Case
        With a closed loop (an error says so when it has none).
    root : path-like
    config : CodegenConfig, keyword-only

    Returns
    -------
    list of Path
        The files written, the manifest last.
    """
    loop = case.require_loop("generated")
    functions = loop_functions(loop)
    directory = Path(root) / case_folder(case.name, config)
    directory.mkdir(parents=True, exist_ok=True)
    origin = f"{case.origin} (case {case.name!r})" if case.origin else f"case {case.name!r}"
    try:  # the runtime monitor, where the declaration bounds every unknown it reads (dzsym.codegen.monitor)
        monitor = monitor_functions(case, precision=config.precision)
        watched, monitor_entry = (monitor.start, monitor.step), {
            "functions": {kind: _signature(f) for kind, f in (("start", monitor.start), ("step", monitor.step))},
            "conditions": list(monitor.conditions), "unknowns": {k: list(v) for k, v in monitor.unknowns.items()},
            "not_read": list(monitor.unobserved)}
    except ModelError as error:
        watched, monitor_entry = (), {"not_built": str(error)}
    c_file, h_file = emit_c(functions, directory, origin=origin, config=config, extra=watched)
    serialized = directory / f"{c_basename(loop.name)}.casadi"
    serializer = casadi.FileSerializer(str(serialized))
    serializer.pack(list(functions.functions().values()))
    del serializer  # flushes and closes the file
    files = [c_file, h_file, serialized]
    manifest = {
        "format": _MANIFEST_FORMAT,
        "derivation": case.name,
        "generated_from": origin,
        "generated_by": "dzsym generate (dzsym.codegen.emit)",
        "dzsym_version": __version__,
        "source_sha256": source_hash(loop),
        "casadi_version": casadi.__version__,
        "codegen_options": config.options,
        "serialized_order": [kind for kind in FUNCTION_KINDS if kind in functions.functions()],
        "functions": {kind: _signature(f) for kind, f in functions.functions().items()},
        "monitor": monitor_entry,
        "states": [str(s) for s in loop.states],
        "parameters": [str(p) for p in loop.parameters],
        "output_names": list(functions.output_names),
        "files": {path.name: _file_sha256(path) for path in files},
    }
    manifest_path = directory / MANIFEST_NAME
    manifest_path.write_text(json.dumps(manifest, indent=2, sort_keys=False) + "\n")
    return [*files, manifest_path]


def _written_before(directory: Path) -> list:
    """The files the last generation wrote into ``directory``, from its manifest (none if it has none)."""
    try:
        manifest = json.loads((directory / MANIFEST_NAME).read_text())
    except (OSError, ValueError):
        return []
    files = manifest.get("files", {}) if isinstance(manifest, dict) else {}
    names = [*files, MANIFEST_NAME] if isinstance(files, dict) else []
    source = f"the manifest {str(directory / MANIFEST_NAME)!r}"
    for name in names:  # a manifest is input: a name that leaves the folder is refused, never removed
        inside(directory, name, source=source)
    return names


def generate(cases, root, *, config: CodegenConfig = DEFAULT_CONFIG) -> list[Path]:
    """Write ``<root>/<name>/`` for each case, without ever leaving it half-written.

    Each case is generated into a temporary folder beside its target and installed file by file
    (:func:`dzsym.files.install_files`), under a lock on ``<root>/.dzsym-generate.lock`` so that two
    generations at once take turns. A file the previous generation wrote (its manifest says) and this
    one does not is removed; a file dzsym did not write is kept.

    Returns
    -------
    list of Path
        Every file written.
    """
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    written = []
    with exclusive_lock(root / LOCK_NAME):
        for case in cases:
            staging = Path(tempfile.mkdtemp(dir=root, prefix=f".{case.name}.staging-"))
            try:
                files = write_case(case, staging, config=config)
                folder = case_folder(case.name, config)
                target = root / folder
                install_files(staging / folder, target, written_before=_written_before(target))
            finally:
                shutil.rmtree(staging, ignore_errors=True)
            written.extend(target / path.name for path in files)
    return written


def check(cases, root, *, config: CodegenConfig = DEFAULT_CONFIG) -> list[str]:
    """Regenerate the cases into a temporary folder and compare with ``root``.

    Returns
    -------
    list of str
        The stale files as ``<name>/<file>`` with why (``differs``, ``missing``, ``not generated``);
        empty when ``root`` is up to date.
    """
    root = Path(root)
    stale = []
    with tempfile.TemporaryDirectory(prefix="dzsym-generate-check-") as fresh:
        for case in cases:
            write_case(case, fresh, config=config)
            name = case_folder(case.name, config)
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
