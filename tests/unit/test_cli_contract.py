"""The command line's contract at its edges: numbers, paths, names, malformed math, stdout.

Each bad input is refused with exit 64 and one line of dzsym's own naming the option or field and its
value, before the work starts (nothing on stdout, no traceback); the work a user asked for is never lost
to a path found bad after it; ``--json`` stdout holds JSON alone; a closed stdout is not a pass.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dzsym.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
FIRST_ORDER = str(EXAMPLES / "first_order.py")
AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _refused(capsys, argv, match, *, code=64):
    started = time.perf_counter()
    got = main(argv)
    captured = capsys.readouterr()
    assert got == code, (argv, captured.err)
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert match in lines[0], lines[0]
    assert captured.out == "", captured.out
    return lines[0], time.perf_counter() - started


NUMBERS = [
    (["simulate", FIRST_ORDER, "--t-final", "1e308"], "--t-final 1e+308"),
    (["simulate", FIRST_ORDER, "--method", "adaptive", "--rtol", "1e308"], "--rtol 1e+308"),
    (["simulate", FIRST_ORDER, "--method", "adaptive", "--rtol", "1"], "--rtol 1.0"),
    (["simulate", FIRST_ORDER, "--method", "adaptive", "--atol", "1e308"], "--atol 1e+308"),
    (["sweep", FIRST_ORDER, "--samples", "1", "--t-final", "1e308"], "--t-final 1e+308"),
    (["sweep", FIRST_ORDER, "--samples", "1", "--t-final", "inf"], "--t-final inf"),
    (["sweep", FIRST_ORDER, "--samples", "1", "--seed", str(2**63)], f"--seed {2**63}"),
    (["sweep", FIRST_ORDER, "--samples", str(2**63)], f"--samples {2**63}"),
    (["verify", FIRST_ORDER, "--jobs", str(10**20)], f"--jobs {10**20}"),
    (["verify", FIRST_ORDER, "--jobs", "0"], "--jobs 0"),
    (["verify", FIRST_ORDER, "--timeout", "1e308"], "--timeout 1e+308"),
    (["check", FIRST_ORDER, "--timeout", "1e308"], "--timeout 1e+308"),
    (["check", FIRST_ORDER, "--seed", str(2**63)], f"--seed {2**63}"),
    (["mutate", FIRST_ORDER, "--timeout", "nan"], "--timeout nan"),
    (["mutate", FIRST_ORDER, "--timeout", "inf"], "--timeout inf"),
    (["mutate", FIRST_ORDER, "--timeout", "-1"], "--timeout -1.0"),
    (["mutate", FIRST_ORDER, "--timeout", "0"], "--timeout 0.0"),
    (["mutate", FIRST_ORDER, "--timeout", "1e308"], "--timeout 1e+308"),
    (["mutate", FIRST_ORDER, "--jobs", str(10**20)], f"--jobs {10**20}"),
    (["experiment", "paper000", "--t-final", "nan"], "--t-final nan"),
    (["sweep", FIRST_ORDER, "--samples", "2", "--workers", str(10**20)], f"--workers {10**20}"),
    (["sweep", FIRST_ORDER, "--samples", "2", "--chunk", str(2**63)], f"--chunk {2**63}"),
    (["check", FIRST_ORDER, "--draws", str(2**63)], f"--draws {2**63}"),
    (["mutate", FIRST_ORDER, "--samples", str(2**63)], f"--samples {2**63}"),
]


@pytest.mark.parametrize("argv, match", NUMBERS, ids=[" ".join(a[2:]) or a[0] for a, _ in NUMBERS])
def test_a_number_out_of_range_is_refused_before_the_work(argv, match, capsys, tmp_path):
    if "--seed" in argv and argv[0] == "sweep":
        argv = [*argv, "--store", str(tmp_path / "s.sweep")]
    _refused(capsys, argv, match)
    assert not (tmp_path / "s.sweep").exists()


def test_experiment_t_final_too_long_names_it(capsys, tmp_path):
    line, _ = _refused(capsys, ["experiment", "paper000", "--t-final", "1e308", "--out", str(tmp_path / "e")],
                       "t_final=1e+308")
    assert "steps" in line and not list((tmp_path / "e").glob("*.png"))


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("mine\n")
    return path


def _paths(tmp_path, a_file):
    return [
        (["simulate", FIRST_ORDER, "--plot", "/proc/x.png"], "--plot '/proc/x.png' cannot be written"),
        (["simulate", FIRST_ORDER, "--plot", str(tmp_path / "notes.txt")], "cannot write .txt"),
        (["simulate", FIRST_ORDER, "--plot", str(tmp_path / "plot")], "has no extension"),
        (["simulate", FIRST_ORDER, "--plot", str(a_file / "p.png")], "is a file"),
        (["generate", "--output", str(a_file / "gen"), FIRST_ORDER], "lies under"),
        (["generate", "--output", str(a_file), FIRST_ORDER], "is a file, not a folder"),
        (["generate", "--output", "/proc/dzsym-gen", FIRST_ORDER], "--output '/proc/dzsym-gen' cannot be"),
        (["sweep", FIRST_ORDER, "--samples", "2", "--store", "/proc/s.sweep"], "--store '/proc/s.sweep'"),
        (["sweep", FIRST_ORDER, "--samples", "2", "--store", str(a_file)], "is a file"),
        (["check", FIRST_ORDER, "--out", str(a_file / "report")], "--out"),
        (["experiment", "paper000", "--out", str(a_file / "figs")], "lies under"),
        (["experiment", "paper000", "--out", "/proc/figs"], "--out '/proc/figs' cannot be"),
        (["mutate", FIRST_ORDER, "--write", "/proc/m.json"], "--write '/proc/m.json' cannot be written"),
        (["mutate", FIRST_ORDER, "--write", str(a_file / "m.json")], "is a file"),
    ]


@pytest.mark.parametrize("index", range(14))
def test_a_path_that_cannot_be_written_is_refused_before_the_work(index, tmp_path, a_file, capsys):
    argv, match = _paths(tmp_path, a_file)[index]
    _, seconds = _refused(capsys, argv, match)
    assert seconds < 30  # refused at once, not after the run (a run of any of these takes longer)
    assert a_file.read_text() == "mine\n"


@pytest.mark.skipif(AS_ROOT, reason="root writes into a read-only folder; /proc stands for it above")
@pytest.mark.parametrize("argv, match", [
    (["simulate", FIRST_ORDER, "--plot", "{ro}/x.png"], "--plot"),
    (["generate", "--output", "{ro}/gen", FIRST_ORDER], "--output"),
    (["sweep", FIRST_ORDER, "--samples", "2", "--store", "{ro}/s.sweep"], "--store"),
    (["experiment", "paper000", "--out", "{ro}/figs"], "--out"),
    (["mutate", FIRST_ORDER, "--write", "{ro}/m.json"], "--write"),
])
def test_a_read_only_folder_is_refused(argv, match, tmp_path, capsys):
    read_only = tmp_path / "ro"
    read_only.mkdir()
    read_only.chmod(0o555)
    try:
        _refused(capsys, [a.format(ro=read_only) for a in argv], match)
    finally:
        read_only.chmod(0o755)


def test_plot_replaces_an_existing_file_whole_keeping_its_mode_and_says_so(tmp_path, capsys):
    plot = tmp_path / "run.svg"
    plot.write_text("old\n")
    plot.chmod(0o640)
    assert main(["simulate", FIRST_ORDER, "--t-final", "0.2", "--plot", str(plot)]) == 0
    captured = capsys.readouterr()
    assert f"plot: {plot} (replaced the existing file)" in captured.err
    assert plot.read_text().lstrip().startswith("<?xml") and stat.S_IMODE(plot.stat().st_mode) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.svg"]  # no .partial left, no run.svg.png


def test_the_results_are_printed_before_a_plot_that_fails(tmp_path, monkeypatch, capsys):
    from dzsym.cli import simulate as simulate_command
    from dzsym.errors import ModelError

    def fails(run, path):
        raise ModelError(f"--plot {str(path)!r}: the disk is full")

    monkeypatch.setattr(simulate_command, "save_plot", fails)
    assert main(["simulate", FIRST_ORDER, "--t-final", "0.2", "--json", "--plot", str(tmp_path / "p.png")]) == 64
    captured = capsys.readouterr()
    assert json.loads(captured.out)["properties"] and "the disk is full" in captured.err


def test_mutate_prints_its_report_before_writing_and_a_failed_write_is_one_line(tmp_path, monkeypatch, capsys):
    from dzsym.cli import mutate as mutate_command
    from dzsym.mutate import MutationReport

    monkeypatch.setattr(mutate_command, "run_mutants", lambda case, **_: MutationReport(case.name, (), 1.0))

    def disk_full(path, text):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(mutate_command, "atomic_write_text", disk_full)
    code = main(["mutate", FIRST_ORDER, "--json", "--write", str(tmp_path / "m.json")])
    captured = capsys.readouterr()
    assert code == 64 and json.loads(captured.out)["case"] == "first_order"
    assert "--write" in captured.err and "No space left" in captured.err and "Traceback" not in captured.err


def _law(tmp_path, body: str) -> str:
    path = tmp_path / "law.py"
    path.write_text(f"import sys\nsys.path.insert(0, {str(EXAMPLES)!r})\nfrom dataclasses import replace\n"
                    "import sympy as sp\nfrom dzsym import Claim, Derivation\nimport first_order as base\n" + body)
    return str(path)


LAWS = [
    ("CASE = replace(base.CASE, name='../../escaped')\n", "case name='../../escaped'"),
    ("CASE = replace(base.CASE, name='x' * 300)\n", "300 characters"),
    ("CASE = replace(base.CASE, state_box={'x_1': (1, -1)})\n", "is inverted"),
    ("d = base.CASE.derivations[0]\nCASE = replace(base.CASE, derivations=(d.with_claims(Claim(None, d.claims[0].bound)),))\n",
     "claim id=None"),
    ("d = base.CASE.derivations[0]\nCASE = replace(base.CASE, derivations=(d.with_claims(Claim('X', sp.nan)),))\n",
     "claim 'X': bound = nan"),
    ("d = base.CASE.derivations[0]\nCASE = replace(base.CASE, derivations=(d.with_claims(Claim('X', sp.zoo)),))\n",
     "claim 'X': bound = zoo"),
    ("d = base.CASE.derivations[0]\ns = d.states[0]\n"
     "CASE = replace(base.CASE, derivations=(d.with_rate(s, d.dynamics[s] + sp.nan),))\n", "holds nan"),
]


@pytest.mark.parametrize("body, match", LAWS, ids=["escaping name", "long name", "inverted box", "id None",
                                                    "nan bound", "zoo bound", "nan rate"])
@pytest.mark.parametrize("command", ["verify", "generate"])
def test_a_malformed_law_is_bad_input_not_a_finding(body, match, command, tmp_path, capsys):
    argv = [command, _law(tmp_path, body)] + (["--output", str(tmp_path / "out" / "gen")] if command == "generate"
                                               else [])
    _refused(capsys, argv, match)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["law.py"]  # nothing written, inside or outside


NOISY = ("print('a line the law prints at import')\nCASE = base.CASE\n"
         "def _noise():\n    print('and another')\n")


@pytest.mark.parametrize("argv", [
    ["verify", "{law}", "--json"],
    ["sweep", "{law}", "--samples", "1", "--t-final", "0.2", "--json"],
    ["simulate", "{law}", "--t-final", "0.2", "--json"],
    ["list", "{law}", "--json"],
], ids=["verify", "sweep", "simulate", "list"])
def test_json_stdout_holds_only_json_when_the_law_prints(argv, tmp_path, capsys):
    law = _law(tmp_path, NOISY)
    main([a.format(law=law) for a in argv])
    captured = capsys.readouterr()
    json.loads(captured.out)
    assert "a line the law prints at import" in captured.err


def test_a_law_printing_at_import_in_a_real_process_keeps_stdout_json(tmp_path):
    law = _law(tmp_path, NOISY)
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "verify", law, "--json"], capture_output=True,
                            text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr
    json.loads(result.stdout)
    assert "a line the law prints at import" in result.stderr


@pytest.mark.parametrize("argv", [["list"], ["verify", str(EXAMPLES / "my_law.py")]], ids=["list", "verify"])
def test_a_closed_stdout_is_not_a_pass(argv):
    process = subprocess.Popen([sys.executable, "-m", "dzsym.cli", *argv], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    process.stdout.close()  # as `dzsym verify | head -0`: the reader is gone before the first line
    _, err = process.communicate(timeout=300)
    assert process.returncode == 141, err
    assert "Traceback" not in err and "Exception ignored" not in err, err


def test_atomic_writes_keep_the_mode_of_the_file_they_replace_and_new_files_get_the_umask(tmp_path):
    from dzsym.files import atomic_write_text

    mine = tmp_path / "mine.json"
    mine.write_text("{}")
    mine.chmod(0o644)
    atomic_write_text(mine, "[]")
    assert stat.S_IMODE(mine.stat().st_mode) == 0o644 and mine.read_text() == "[]"
    mine.chmod(0o600)
    atomic_write_text(mine, "[1]")
    assert stat.S_IMODE(mine.stat().st_mode) == 0o600
    previous = os.umask(0o027)
    try:
        atomic_write_text(tmp_path / "new.json", "[]")
        (tmp_path / "open.json").write_text("[]")
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "new.json").stat().st_mode) == stat.S_IMODE(
        (tmp_path / "open.json").stat().st_mode) == 0o640


@pytest.fixture(scope="module")
def two_chunk_store(tmp_path_factory):
    store = tmp_path_factory.mktemp("stores") / "fo.sweep"
    assert main(["sweep", FIRST_ORDER, "--samples", "4", "--chunk", "2", "--t-final", "0.2",
                 "--store", str(store)]) == 0
    return store


def _damage(store: Path, how: str) -> None:
    second = store / "chunk-000001.parquet"
    if how == "truncated":
        second.write_bytes(second.read_bytes()[:100])
    elif how == "garbage":
        second.write_bytes(b"not a parquet file\n" * 10)
    elif how == "foreign columns":
        import pyarrow as pa
        import pyarrow.parquet as pq

        pq.write_table(pa.table({"x": [1.0, 2.0]}), second)
    else:  # another chunk's rows under this chunk's name
        second.write_bytes((store / "chunk-000000.parquet").read_bytes())


@pytest.mark.parametrize("how", ["truncated", "garbage", "foreign columns", "another chunk's draws"])
def test_resume_names_a_damaged_or_foreign_chunk_file_and_what_to_do(how, two_chunk_store, tmp_path, capsys):
    import shutil

    store = tmp_path / "copy.sweep"
    shutil.copytree(two_chunk_store, store)
    _damage(store, how)
    before = (store / "chunk-000001.parquet").read_bytes()
    line, _ = _refused(capsys, ["sweep", FIRST_ORDER, "--samples", "4", "--t-final", "0.2", "--store", str(store),
                                "--resume"], "chunk file 'chunk-000001.parquet' is not this sweep's")
    assert "move it out of the store" in line
    assert (store / "chunk-000001.parquet").read_bytes() == before


def test_the_help_lists_the_closed_stdout_code(capsys):
    assert main([]) == 64
    assert "\n  141  stdout was closed" in capsys.readouterr().out


def test_resume_under_other_blow_up_limits_is_refused(two_chunk_store, tmp_path, capsys):
    # a draw that blows up under one bound may pass under another: the rows of both must not mix
    import shutil

    store = tmp_path / "copy.sweep"
    shutil.copytree(two_chunk_store, store)
    line, _ = _refused(capsys, ["sweep", FIRST_ORDER, "--samples", "6", "--t-final", "0.2", "--store", str(store),
                                "--resume", "--limit", "v=1e7"], "holds another sweep: its limits")
    assert "'v', 10000000.0" in line
    assert main(["sweep", FIRST_ORDER, "--samples", "6", "--t-final", "0.2", "--store", str(store), "--resume"]) == 0
