"""Session fixtures for the codegen tests: each bundled loop built, translated and compiled once.

Compiled libraries go to :func:`dzsym.codegen.build.default_cache_directory`, keyed by the hash of
their C source, so a second session reuses them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dzsym.codegen.build import find_c_compiler
from dzsym.codegen.functions import compiled_loop_functions, loop_functions
from dzsym.load import bundled_cases

REPOSITORY = Path(__file__).resolve().parents[2]
GENERATED = REPOSITORY / "generated"


@pytest.fixture(scope="session")
def closed_loops() -> dict:
    return {case.name: case.loop for case in bundled_cases()}


@pytest.fixture(scope="session")
def in_memory(closed_loops) -> dict:
    return {name: loop_functions(loop) for name, loop in closed_loops.items()}


@pytest.fixture(scope="session")
def c_compiler() -> str:
    compiler = find_c_compiler()
    if compiler is None:
        pytest.skip("no C compiler on this machine")
    return compiler


@pytest.fixture(scope="session")
def compiled(closed_loops, c_compiler) -> dict:
    return {name: compiled_loop_functions(loop) for name, loop in closed_loops.items()}
