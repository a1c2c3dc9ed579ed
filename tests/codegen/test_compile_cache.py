"""The compile cache (issue 22): a library is loaded only when built from the C dzsym generates now; a
damaged entry is repaired once; an unusable cache folder falls back to a temporary one, said once."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import casadi
import pytest

from dzsym.codegen import build
from dzsym.codegen.build import build_shared_library, compile_shared_library, source_digest, verified
from dzsym.codegen.config import CodegenConfig

pytestmark = pytest.mark.compiled
TOUR_LAW = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")


def _twice():
    x = casadi.SX.sym("x")
    return casadi.Function("twice", [x], [2 * x])


def _entry(tmp_path):
    config = CodegenConfig(cache_directory=tmp_path / "cache")
    library = build_shared_library([_twice()], "tiny", config=config)
    return config, library, library.with_name("tiny.c")


def _load(library) -> float:
    return float(casadi.external("twice", str(library))(3.0))


@pytest.fixture(autouse=True)
def _fresh_probe_memory(monkeypatch):
    monkeypatch.setattr(build, "_USABLE", {})


def test_a_library_built_from_an_edited_cached_c_is_never_loaded(tmp_path, c_compiler):
    config, library, cached_c = _entry(tmp_path)
    assert _load(library) == 6.0
    # The cached copy edited (2*x -> 5*x) and compiled in place of the library, with its own digests:
    # the library's bytes match their digest, but it was not built from the C dzsym generates.
    edited = cached_c.read_text().replace("2.", "5.")
    assert edited != cached_c.read_text()
    cached_c.write_text(edited)
    compile_shared_library(cached_c, library, compiler=c_compiler)
    assert _load(library) == 15.0 and verified(library)
    assert not verified(library, source_digest(edited.replace("5.", "2.")))
    rebuilt = build_shared_library([_twice()], "tiny", config=config)
    assert rebuilt == library and _load(library) == 6.0
    assert "5." not in cached_c.read_text()  # the cached copy repaired too


def test_an_edited_cached_c_is_not_compiled_when_the_library_is_rebuilt(tmp_path):
    config, library, cached_c = _entry(tmp_path)
    cached_c.write_text(cached_c.read_text().replace("2.", "5."))
    library.unlink()
    assert _load(build_shared_library([_twice()], "tiny", config=config)) == 6.0


def test_a_damaged_cached_c_is_repaired_once_and_the_library_kept(tmp_path):
    config, library, cached_c = _entry(tmp_path)
    good = cached_c.read_bytes()
    built = library.stat().st_mtime_ns
    cached_c.write_bytes(good[: len(good) // 2] + b"\x00garbage")
    build_shared_library([_twice()], "tiny", config=config)
    assert cached_c.read_bytes() == good
    assert library.stat().st_mtime_ns == built  # the library was right: not recompiled
    repaired = cached_c.stat().st_mtime_ns
    build_shared_library([_twice()], "tiny", config=config)
    assert cached_c.stat().st_mtime_ns == repaired and library.stat().st_mtime_ns == built


def test_a_damaged_library_is_rebuilt_once(tmp_path):
    config, library, _ = _entry(tmp_path)
    library.write_bytes(library.read_bytes()[:100])
    build_shared_library([_twice()], "tiny", config=config)
    assert _load(library) == 6.0 and verified(library)
    rebuilt = library.stat().st_mtime_ns
    build_shared_library([_twice()], "tiny", config=config)
    assert library.stat().st_mtime_ns == rebuilt


def test_a_digest_file_without_the_source_digest_is_rebuilt(tmp_path):
    config, library, _ = _entry(tmp_path)
    sidecar = library.with_name(library.name + ".sha256")
    sidecar.write_text(sidecar.read_text().split()[0] + "\n")  # the format of dzsym before the C was covered
    assert not verified(library, source_digest(library.with_name("tiny.c").read_bytes()))
    build_shared_library([_twice()], "tiny", config=config)
    assert len(sidecar.read_text().split()) == 2


def _unusable_cases(tmp_path):
    a_file = tmp_path / "a-file"
    a_file.write_text("not a folder\n")
    return {"a regular file": a_file, "under a regular file": a_file / "codegen", "on /proc": Path("/proc/dzsym-cache")}


@pytest.mark.parametrize("kind", ["a regular file", "under a regular file", "on /proc"])
def test_an_unusable_cache_folder_falls_back_to_a_temporary_one_said_once(tmp_path, kind):
    wanted = _unusable_cases(tmp_path)[kind]
    config = CodegenConfig(cache_directory=wanted)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = build_shared_library([_twice()], "tiny", config=config)
        second = build_shared_library([_twice()], "tiny", config=config)
    said = [str(w.message) for w in caught if "compile cache folder" in str(w.message)]
    assert len(said) == 1 and str(wanted) in said[0]
    assert first == second and not str(first).startswith(str(wanted)) and _load(first) == 6.0


def test_a_read_only_cache_folder_falls_back(tmp_path, monkeypatch):
    wanted = tmp_path / "read-only"
    wanted.mkdir()
    if os.geteuid() == 0:  # root writes through mode bits: refuse the probe as a read-only mount would
        def refuse(*args, **kwargs):
            raise PermissionError(13, "Read-only file system")
        monkeypatch.setattr(build.tempfile, "mkstemp", refuse)
    else:
        wanted.chmod(0o500)
    with pytest.warns(RuntimeWarning, match="read-only.*cannot be used|cannot be used"):
        found = build.cache_folder(CodegenConfig(cache_directory=wanted))
    assert found != wanted and found.is_dir()
    wanted.chmod(0o700)


@pytest.mark.simulation
@pytest.mark.parametrize("kind", ["a regular file", "on /proc"])
def test_simulate_with_an_unusable_cache_runs_compiled_and_says_so_once(tmp_path, kind):
    wanted = _unusable_cases(tmp_path)[kind]
    env = {**os.environ, "DZSYM_CACHE_DIR": str(wanted)}
    done = subprocess.run([sys.executable, "-m", "dzsym.cli", "simulate", TOUR_LAW, "--t-final", "0.05", "--json"],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("compile cache folder") == 1 and str(wanted) in done.stderr
    assert '"properties"' in done.stdout
