"""Compiled C: the generated library, a C program linking it, inf/nan, compiler failures, fallback."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from dzsym.codegen import build
from dzsym.codegen.build import compile_shared_library
from dzsym.codegen.functions import compiled_loop_functions
from dzsym.errors import CodegenError

from .conftest import GENERATED

HERE = GENERATED.parent / "tests" / "codegen"


@pytest.mark.compiled
def test_compiled_functions_are_external_and_keep_their_names(compiled, in_memory):
    for name, functions in compiled.items():
        for kind, function in functions.functions().items():
            reference = getattr(in_memory[name], kind)
            assert function.class_name() == "External", f"{name} {kind} is not compiled"
            assert function.name_in() == reference.name_in() and function.name_out() == reference.name_out()


@pytest.mark.compiled
@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_inf_and_nan_pass_through_compiled_code_as_in_memory(compiled, in_memory, closed_loops, bad):
    for name, loop in closed_loops.items():
        p = loop.parameter_vector()
        for index in range(len(loop.states)):
            x = np.array(loop.initial_state, dtype=float)
            x[index] = bad
            for kind in ("rhs", "outputs", "controller", "adaptation", "rk4_step"):
                args = (0.5, x, p, 1e-3) if kind == "rk4_step" else (0.5, x, p)
                expected = np.asarray(getattr(in_memory[name], kind)(*args), dtype=float)
                actual = np.asarray(getattr(compiled[name], kind)(*args), dtype=float)
                np.testing.assert_array_equal(actual, expected, err_msg=f"{name} {kind} with x[{index}]={bad}")
        dead_zone = compiled[name].dead_zone
        assert float(dead_zone(math.inf, p)) == math.inf
        assert float(dead_zone(-math.inf, p)) == -math.inf
        # No dead-zone condition holds for a nan command: the generated code returns the dead band's 0.
        assert float(dead_zone(math.nan, p)) == float(in_memory[name].dead_zone(math.nan, p)) == 0.0


@pytest.mark.compiled
def test_a_c_program_links_the_generated_controller(tmp_path, c_compiler, in_memory, closed_loops):
    name = "wang2004"
    program = tmp_path / "call_controller"
    subprocess.run(
        [c_compiler, "-O2", f"-DDZ_HEADER=\"{name}.h\"", f"-DDZ_F={name}_controller", f"-I{GENERATED / name}",
         str(HERE / "call_controller.c"), str(GENERATED / name / f"{name}.c"), "-o", str(program), "-lm"],
        check=True, capture_output=True, text=True,
    )
    loop = closed_loops[name]
    rng = np.random.default_rng(2004)
    for _ in range(5):
        t = rng.uniform(0, 10)
        x = np.array(loop.initial_state) + rng.uniform(-1, 1, len(loop.states))
        p = np.array(loop.parameter_vector())
        stdin = " ".join(repr(float(a)) for a in (t, *x, *p))
        printed = subprocess.run([str(program)], input=stdin, capture_output=True, text=True, check=True).stdout
        expected = float(in_memory[name].controller(t, x, p))
        assert float(printed) == pytest.approx(expected, rel=1e-14, abs=1e-14)


@pytest.mark.compiled
def test_compiler_failure_shows_the_compilers_message(tmp_path, c_compiler):
    source = tmp_path / "broken.c"
    source.write_text("int broken(void) { return undeclared_name_xyz; }\n")
    with pytest.raises(CodegenError) as raised:
        compile_shared_library(source, tmp_path / "broken.so", compiler=c_compiler)
    message = str(raised.value)
    assert "undeclared_name_xyz" in message and "broken.c" in message
    assert not (tmp_path / "broken.so").exists()


def test_no_compiler_falls_back_to_in_memory_with_a_warning(monkeypatch, tmp_path, closed_loops):
    monkeypatch.setattr(build, "find_c_compiler", lambda: None)
    with pytest.warns(RuntimeWarning, match="no C compiler found"):
        functions = compiled_loop_functions(closed_loops["sato2005"], directory=tmp_path)
    assert functions.controller.class_name() != "External"
    assert list(tmp_path.iterdir()) == []


def test_missing_compiler_is_a_compiler_not_found_error(monkeypatch, tmp_path):
    monkeypatch.setattr(build, "find_c_compiler", lambda: None)
    with pytest.raises(build.CompilerNotFound, match="no C compiler found"):
        compile_shared_library(tmp_path / "a.c", tmp_path / "a.so")


def test_a_compiler_that_cannot_run_is_a_codegen_error(tmp_path):
    with pytest.raises(CodegenError, match="could not run the C compiler"):
        compile_shared_library(tmp_path / "a.c", tmp_path / "a.so", compiler=str(tmp_path / "no-such-cc"))
