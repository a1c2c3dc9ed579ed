"""The house has one direction: model -> derive -> (prove | codegen) -> simulate -> testing -> sweep ->
experiments -> load -> (benchmarks | mutate) -> pipeline -> report -> cli, with no cycle and no import that dodges
one.

Walks every module's ``import`` statements (module level and inside functions) with :mod:`ast`.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "dzsym"

#: The layer of each top-level part of the package; an import may only go to the same part or a lower layer.
LAYERS = {
    "errors": 0, "status": 0, "files": 0, "interrupts": 0, "model": 0,
    "derive": 1,
    "prove": 2, "codegen": 2,
    "simulate": 3,
    "testing": 4,
    "sweep": 5,
    "experiments": 6,
    "load": 7,
    "benchmarks": 8, "mutate": 8,
    "pipeline": 9,
    "report": 10,
    "cli": 11,
}


def _modules() -> dict:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


MODULES = _modules()


def _imports(path: Path):
    """``(imported module, line, inside a function)`` for every import statement of a file, and for every
    module a module-level ``COMMAND_MODULES`` table names (the command line imports a command's module when
    that command runs: an edge of the house like any other, checked like any other)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    functions = [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]
    inside = {id(n) for f in functions for n in ast.walk(f)}
    for node in tree.body:
        if (isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "COMMAND_MODULES"
                                                 for t in node.targets) and isinstance(node.value, ast.Dict)):
            for value in node.value.values:
                yield value.value, node.lineno, False
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno, id(node) in inside
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module, node.lineno, id(node) in inside
            for alias in node.names:  # ``from dzsym.cli import bench`` imports the module dzsym.cli.bench
                if f"{node.module}.{alias.name}" in MODULES:
                    yield f"{node.module}.{alias.name}", node.lineno, id(node) in inside


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _edges():
    for name, path in MODULES.items():
        for target, line, in_function in _imports(path):
            if target == "dzsym" or target.startswith("dzsym.") or target.split(".")[0] == "derivations":
                yield name, target, line, in_function


def _bundle(module: str) -> bool:
    return module.split(".")[0] == "derivations" or module == "dzsym.bundled" or module.startswith("dzsym.bundled.")


def test_every_part_has_a_layer():
    assert {_part(m) for m in MODULES if _part(m)} <= set(LAYERS)


def test_no_import_inside_a_function_reaches_into_dzsym():
    offenders = [f"{src}:{line} imports {dst}" for src, dst, line, inside in _edges() if inside]
    assert not offenders, offenders


def test_no_arrow_from_an_earlier_layer_to_a_later_one():
    offenders = []
    for src, dst, line, _ in _edges():
        if _bundle(dst):
            continue
        a, b = _part(src), _part(dst)
        if not a or not b or a == b:
            continue
        if LAYERS[b] > LAYERS[a] or (LAYERS[b] == LAYERS[a] and a != b and LAYERS[a] != 0):
            offenders.append(f"{src}:{line} ({a}, layer {LAYERS[a]}) imports {dst} ({b}, layer {LAYERS[b]})")
    assert not offenders, offenders


def test_only_the_loader_imports_the_bundled_laws():
    importers = sorted({src for src, dst, _, _ in _edges() if _bundle(dst)})
    assert importers == ["dzsym.load"]


def test_the_wheel_lists_every_subpackage():
    import tomllib

    config = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    packages = {m for m in MODULES if (PACKAGE.parent / m.replace(".", "/") / "__init__.py").is_file()}
    assert packages <= set(config["packages"])
    assert config["package-dir"] == {"dzsym.bundled": "derivations", "dzsym.bundled.generated": "generated"}


def test_no_import_cycle_between_files():
    graph = {name: set() for name in MODULES}
    for src, dst, _, _ in _edges():
        if dst in MODULES and dst != src:
            graph[src].add(dst)
    # A package's __init__ is imported before its modules; an edge from it is an ordinary edge.
    state, cycle = {}, []

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                cycle.append(" -> ".join([*trail[trail.index(nxt):], nxt]))
            elif nxt not in state:
                visit(nxt, [*trail, nxt])
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    assert not cycle, cycle


@pytest.mark.parametrize("name", sorted(m for m in MODULES if m != "dzsym" and not m.rsplit(".", 1)[-1].startswith("_")))
def test_every_module_declares_all_or_is_a_package_docstring(name):
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    assigned = {t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets
                if isinstance(t, ast.Name)}
    has_code = any(isinstance(node, (ast.FunctionDef, ast.ClassDef)) for node in tree.body)
    assert "__all__" in assigned or not has_code, f"{name} defines functions or classes but no __all__"


def test_the_command_table_names_every_command_module():
    """Every command module is in the command line's table (so its imports are read as edges above), and
    every table entry is a module that registers the command it is listed under."""
    import argparse
    import importlib

    from dzsym.cli import COMMAND_MODULES

    commands = {m for m in MODULES if m.startswith("dzsym.cli.")
                and any(isinstance(n, ast.FunctionDef) and n.name == "register"
                        for n in ast.parse(MODULES[m].read_text(encoding="utf-8")).body)}
    assert commands == set(COMMAND_MODULES.values())
    for name, module in COMMAND_MODULES.items():
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(module).register(sub)
        assert name in sub.choices, (name, module)

