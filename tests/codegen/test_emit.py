"""generated/: up to date, deterministic, with a manifest; ``dzsym generate --check`` finds stale files."""

from __future__ import annotations

import json
import shutil

import casadi
import numpy as np
import pytest

import dzsym
from dzsym.cli import main
from dzsym.codegen.emit import CODEGEN_OPTIONS, MANIFEST_NAME, source_hash, write_case
from dzsym.load import load_case

from .conftest import GENERATED


@pytest.fixture(scope="module")
def generated_copy(tmp_path_factory):
    copy = tmp_path_factory.mktemp("generated") / "generated"
    shutil.copytree(GENERATED, copy)
    return copy


def test_generate_check_passes_on_the_committed_folder(capsys):
    assert main(["generate", "--check", "--output", str(GENERATED)]) == 0
    assert "up to date" in capsys.readouterr().out


def test_generate_check_names_a_modified_a_missing_and_an_extra_file(generated_copy, capsys):
    c_file = generated_copy / "sato2005" / "sato2005.c"
    c_file.write_text(c_file.read_text().replace("casadi_real", "float", 1))
    (generated_copy / "jasim_t1" / MANIFEST_NAME).unlink()
    (generated_copy / "wang2004" / "notes.txt").write_text("hand-written\n")
    assert main(["generate", "--check", "--output", str(generated_copy)]) == 1
    err = capsys.readouterr().err
    assert "sato2005/sato2005.c (differs)" in err
    assert "jasim_t1/manifest.json (missing)" in err
    assert "wang2004/notes.txt (not generated" in err
    assert "jasim_t2" not in err


def test_generation_is_byte_identical_when_run_twice(tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    for root in (first, second):
        write_case(load_case("jasim_t2"), root)
    names = sorted(p.name for p in (first / "jasim_t2").iterdir())
    assert names == ["jasim_t2.c", "jasim_t2.casadi", "jasim_t2.h", MANIFEST_NAME]
    for name in names:
        assert (first / "jasim_t2" / name).read_bytes() == (second / "jasim_t2" / name).read_bytes(), name


def test_generated_files_hold_nothing_run_dependent(tmp_path):
    write_case(load_case("wang2004"), tmp_path)
    for path in (tmp_path / "wang2004").iterdir():
        text = path.read_bytes()
        assert str(tmp_path).encode() not in text, path.name


def test_manifest_records_source_hash_versions_options_and_file_hashes(closed_loops):
    import hashlib

    for name, loop in closed_loops.items():
        manifest = json.loads((GENERATED / name / MANIFEST_NAME).read_text())
        assert manifest["source_sha256"] == source_hash(loop)
        assert manifest["casadi_version"] == casadi.__version__
        assert manifest["dzsym_version"] == dzsym.__version__
        assert manifest["codegen_options"] == CODEGEN_OPTIONS
        for file, digest in manifest["files"].items():
            assert hashlib.sha256((GENERATED / name / file).read_bytes()).hexdigest() == digest
        assert manifest["functions"]["rk4_step"]["inputs"] == ["t", "x", "p", "dt"]
        assert ("observer" in manifest["functions"]) == bool(loop.laws.get("observer"))


def test_c_files_open_with_a_do_not_edit_header():
    for path in sorted(GENERATED.glob("*/*.[ch]")):
        head = path.read_text()[:400]
        assert head.startswith("/* Generated from derivations/") and "DO NOT EDIT" in head, path


def test_generated_folder_stays_small():
    total = sum(p.stat().st_size for p in GENERATED.rglob("*") if p.is_file())
    assert total < 2_000_000, f"generated/ is {total} bytes"


def test_serialized_functions_round_trip(in_memory, closed_loops):
    for name, functions in in_memory.items():
        manifest = json.loads((GENERATED / name / MANIFEST_NAME).read_text())
        unpacked = casadi.FileDeserializer(str(GENERATED / name / f"{name}.casadi")).unpack()
        assert [f.name() for f in unpacked] == [manifest["functions"][k]["name"] for k in manifest["serialized_order"]]
        loop = closed_loops[name]
        x, p = np.array(loop.initial_state) + 0.3, loop.parameter_vector()
        for kind, loaded in zip(manifest["serialized_order"], unpacked):
            original = getattr(functions, kind)
            args = {"dead_zone": (0.7, p), "rk4_step": (1.5, x, p, 1e-3)}.get(kind, (1.5, x, p))
            np.testing.assert_array_equal(np.asarray(loaded(*args)), np.asarray(original(*args)), err_msg=kind)
        string_round_trip = casadi.Function.deserialize(functions.rk4_step.serialize())
        np.testing.assert_array_equal(np.asarray(string_round_trip(1.5, x, p, 1e-3)),
                                      np.asarray(functions.rk4_step(1.5, x, p, 1e-3)))


def test_generate_refuses_an_unknown_derivation(capsys):
    assert main(["generate", "--check", "no_such_law"]) == 64
    assert "no_such_law" in capsys.readouterr().err
