"""Bad input and faults, as a user meets them: one line of dzsym's own, a documented exit code, nothing lost.

Every case asserts the exit code, a single line on stderr naming the option or field (no traceback),
nothing on stdout before the error, and, where files are involved, that nothing that existed
before is changed or lost.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dzsym import pipeline
from dzsym.cli import main
from dzsym.sweep import search as sweep_search

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
GENERATED = Path(__file__).resolve().parents[2] / "generated"
FIRST_ORDER = str(EXAMPLES / "first_order.py")


def _one_line_error(capsys, code_expected, argv, *, match):
    code = main(argv)
    captured = capsys.readouterr()
    assert code == code_expected, (argv, captured.err)
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert match in lines[0], lines[0]
    assert captured.out == "", captured.out
    return lines[0]


USAGE = [
    (["simulate", "wang2004", "--set", "b_r=nan"], "b_r"),
    (["simulate", "wang2004", "--set", "b_r=inf"], "b_r"),
    (["simulate", "wang2004", "--set", "m_r=-1"], "m_r=-1.0 must be > 0"),
    (["simulate", "wang2004", "--set", "m_r=0"], "m_r=0.0 must be > 0"),
    (["simulate", "wang2004", "--set", "epsilon=0"], "epsilon=0.0 must be > 0"),
    (["simulate", "wang2004", "--set", "b_l=0.7"], "b_l=0.7 must be < 0"),
    (["simulate", "wang2004", "--set", "k_d"], "NAME=VALUE"),
    (["simulate", "wang2004", "--set", "nope=1"], "has no parameter 'nope'"),
    (["simulate", "wang2004", "--dt", "0"], "--dt 0.0 must be a finite number > 0"),
    (["simulate", "wang2004", "--t-final", "0"], "--t-final 0.0 must be a finite number > 0"),
    (["simulate", "wang2004", "--dt", "1e-9"], "GiB"),
    (["simulate", "wang2004", "--plot", "/no/such/folder/w.png"], "--plot"),
    (["simulate", "no_such_law"], "neither a bundled law"),
    (["simulate", str(EXAMPLES / "my_law.py")], "declares no closed loop"),
    (["verify", "--timeout", "nan"], "--timeout nan"),
    (["verify", "--timeout", "0"], "--timeout 0.0"),
    (["verify", "no-such-claim"], "no derivation or claim 'no-such-claim'"),
    (["sweep", "wang2004", "--seed", "-1"], "--seed -1 must be >= 0"),
    (["sweep", "wang2004", "--samples", "0"], "--samples 0 must be >= 1"),
    (["sweep", "wang2004", "--vary", "k_star=0.5:1"], "end 0.5 breaks 'robust gain'"),
    (["sweep", "wang2004", "--vary", "k_star=1"], "--vary 'k_star=1' must be NAME=LOW:HIGH"),
    (["sweep", "wang2004", "--vary", "zeta=1:2"], "'zeta' is not a parameter of 'wang2004'"),
    (["mutate", "wang2004", "--jobs", "0"], "--jobs 0 must be >= 1"),
    (["check", "--draws", "0"], "--draws 0 must be >= 1"),
    (["check", "--timeout", "0"], "--timeout 0.0"),
    (["check", *[a for s in pipeline.SECTIONS for a in ("--skip", s)]], "--skip names every section"),
    (["bench", FIRST_ORDER], "declares no benchmark"),
    (["generate", "no_such_law"], "neither a bundled law"),
    (["experiment", "paper999"], "no experiment 'paper999'"),
]


@pytest.mark.parametrize("argv, match", USAGE, ids=[" ".join(a[:4]) for a, _ in USAGE])
def test_bad_options_are_one_line_and_exit_64(argv, match, capsys):
    _one_line_error(capsys, 64, argv, match=match)


@pytest.mark.parametrize("body, match", [
    ("def derivations():\n    return None\n", "returned None"),
    ("def derivations():\n    raise ValueError('my bug')\n", "ValueError: my bug"),
    ("import sys\nsys.exit(3)\n", "called sys.exit(3)"),
    ("x = (\n", "SyntaxError"),
    ("CASE = 'wang2004'\n", "not a dzsym.Case"),
    ("x = 1\n", "declares no law"),
], ids=["returns None", "raises", "sys.exit", "syntax error", "CASE of the wrong type", "nothing declared"])
def test_a_broken_law_file_is_one_line(body, match, tmp_path, capsys):
    path = tmp_path / "law.py"
    path.write_text(body)
    _one_line_error(capsys, 64, ["verify", str(path)], match=match)


def test_a_law_file_interrupted_while_loading_exits_130(tmp_path, capsys):
    path = tmp_path / "law.py"
    path.write_text("raise KeyboardInterrupt\n")
    _one_line_error(capsys, 130, ["verify", str(path)], match="interrupted")


def test_a_file_that_is_not_python_and_a_results_file_of_the_wrong_shape(tmp_path, capsys):
    notes = tmp_path / "notes.txt"
    notes.write_text("x")
    _one_line_error(capsys, 64, ["verify", str(notes)], match="not a Python file")
    bad = tmp_path / "results.json"
    bad.write_text(json.dumps({"schema": 1, "status": "pass", "sections": {"verify": {"claims": []}}}))
    _one_line_error(capsys, 64, ["report", "--from", str(bad), "--out", str(tmp_path / "r")],
                    match="wrong shape")


def test_a_file_in_the_working_directory_named_like_a_claim_does_not_shadow_it(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "S1-eq21").write_text("not a law\n")
    assert main(["verify", "S1-eq21", "--json"]) == 0
    assert [c["id"] for c in json.loads(capsys.readouterr().out)["claims"]] == ["S1-eq21"]


def test_an_unexpected_error_is_one_line_and_exit_70_with_the_traceback_under_debug(monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(sweep_search, "check_draw", broken)
    _one_line_error(capsys, 70, ["sweep", FIRST_ORDER, "--samples", "1"], match="internal error: ZeroDivisionError")
    assert main(["--debug", "sweep", FIRST_ORDER, "--samples", "1"]) == 70
    assert "Traceback" in capsys.readouterr().err


def test_check_refuses_an_out_that_is_a_file_before_any_work(tmp_path, capsys):
    existing = tmp_path / "report"
    existing.write_text("mine\n")
    started = time.perf_counter()
    _one_line_error(capsys, 64, ["check", FIRST_ORDER, "--out", str(existing)], match="is a file, not a folder")
    assert time.perf_counter() - started < 5 and existing.read_text() == "mine\n"


def test_an_interrupted_check_keeps_its_finished_sections(tmp_path, monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "check_generated", interrupted)
    out = tmp_path / "report"
    assert main(["check", FIRST_ORDER, "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "interrupted; the finished sections (verify, weakest) are in" in err
    results = json.loads((out / "results.json").read_text())
    assert results["partial"] is True and results["sections"]["verify"]["status"] == "pass"
    assert "Partial results" in (out / "report.html").read_text()
    assert main(["report", "--out", str(out)]) == 0  # the partial results render again


def test_an_interrupted_sweep_reports_the_finished_draws(monkeypatch, capsys):
    real, calls = sweep_search.check_draw, []

    def interrupted_on_the_third(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_search, "check_draw", interrupted_on_the_third)
    assert main(["sweep", FIRST_ORDER, "--samples", "5", "--t-final", "0.2"]) == 130
    captured = capsys.readouterr()
    assert "2 of 5 draws" in captured.out and "interrupted after 2 of 5 draws" in captured.err


def test_a_report_removes_its_stale_figures_and_keeps_the_users_files(tmp_path):
    from dzsym.report.build import write_report

    out = tmp_path / "report"
    with_figure = {"schema": 1, "status": "pass", "exit_code": 0, "seconds": 0, "sections": {
        name: {"status": "skipped", "seconds": 0, "note": "x"} for name in pipeline.SECTIONS}}
    with_figure["sections"]["properties"] = {"status": "skipped", "seconds": 0, "figures": {"old": "AAAA"}}
    write_report(with_figure, out)
    assert (out / "figures" / "old.png").is_file()
    (out / "figures" / "mine.png").write_bytes(b"mine")
    (out / "notes.md").write_text("mine")
    without = json.loads(json.dumps(with_figure))
    without["sections"]["properties"] = {"status": "skipped", "seconds": 0, "note": "x"}
    write_report(without, out)
    assert not (out / "figures" / "old.png").exists()
    assert (out / "figures" / "mine.png").read_bytes() == b"mine" and (out / "notes.md").read_text() == "mine"


def test_generate_keeps_a_file_it_did_not_write(tmp_path, capsys):
    assert main(["generate", "--output", str(tmp_path), "wang2004"]) == 0
    (tmp_path / "wang2004" / "notes.txt").write_text("mine\n")
    assert main(["generate", "--output", str(tmp_path), "wang2004"]) == 0
    assert (tmp_path / "wang2004" / "notes.txt").read_text() == "mine\n"


def _dzsym(*args, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "dzsym.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


@pytest.mark.compiled
def test_two_generations_at_once_both_finish(tmp_path):
    first, second = _dzsym("generate", "--output", str(tmp_path)), _dzsym("generate", "--output", str(tmp_path))
    for process in (first, second):
        _, err = process.communicate(timeout=300)
        assert process.returncode == 0, err
    assert main(["generate", "--check", "--output", str(tmp_path)]) == 0


@pytest.mark.compiled
def test_ctrl_c_during_generate_leaves_no_file_missing(tmp_path):
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED, copy)
    before = sorted(p.relative_to(copy) for p in copy.rglob("*") if p.is_file() and p.name != ".dzsym-generate.lock")
    process = _dzsym("generate", "--output", str(copy))
    deadline = time.monotonic() + 120
    while not any("staging" in p.name for p in copy.iterdir()) and time.monotonic() < deadline:
        time.sleep(0.02)  # until the generation has begun writing
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode in (0, 130), err
    after = sorted(p.relative_to(copy) for p in copy.rglob("*") if p.is_file() and p.name != ".dzsym-generate.lock")
    assert after == before
    assert main(["generate", "--check", "--output", str(copy)]) == 0
    assert not [p for p in copy.rglob("*") if "staging" in p.name]


def test_a_truncated_cached_library_is_rebuilt_not_loaded(tmp_path):
    env = {**os.environ, "DZSYM_CACHE_DIR": str(tmp_path / "cache")}
    code = ("from dzsym.load import load_case\nfrom dzsym.codegen.functions import compiled_loop_functions\n"
            f"loop = load_case({FIRST_ORDER!r}).loop\n"
            "print(compiled_loop_functions(loop).rhs(0, loop.initial_state, loop.parameter_vector()))\n")
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    (library,) = (tmp_path / "cache").glob("*/*.so")
    size = library.stat().st_size
    library.write_bytes(library.read_bytes()[:1000])
    again = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert again.stdout == first.stdout and library.stat().st_size == size


def test_verify_leaves_no_hypothesis_folder_in_the_working_directory(tmp_path):
    result = subprocess.run([sys.executable, "-m", "dzsym.cli", "verify", str(EXAMPLES / "my_law.py")],
                            cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr
    assert not (tmp_path / ".hypothesis").exists()


def test_version_and_the_exit_code_table(capsys):
    with pytest.raises(SystemExit):
        from dzsym.cli import build_parser

        build_parser().parse_args(["--version"])
    assert capsys.readouterr().out.startswith("dzsym ")
    assert main([]) == 64
    help_text = capsys.readouterr().out
    for code in ("0 ", "1 ", "2 ", "64 ", "70 ", "130 "):
        assert f"\n  {code}" in help_text


@pytest.mark.parametrize("bound, match", [("x <= 0", "is a relation"), ("None", "is None"),
                                          ("'-x**2 +'", "sympy expression"), ("sp.Matrix([x])", "not a scalar")])
def test_a_claim_that_is_not_a_bound_is_one_line(bound, match, tmp_path, capsys):
    path = tmp_path / "law.py"
    path.write_text("import sympy as sp\nfrom dzsym import Claim, Derivation\nx = sp.Symbol('x', real=True)\n"
                    "def derivations():\n"
                    f"    return [Derivation(name='d', title='d', source='d', dynamics={{x: -x}}, lyapunov=x**2,\n"
                    f"                       claims=(Claim('X', {bound}),))]\n")
    _one_line_error(capsys, 64, ["verify", str(path)], match=match)


def test_sweep_json_stays_valid_json_when_a_draw_blows_up(monkeypatch, capsys):
    from dzsym.errors import SimulationError

    real, calls = sweep_search.check_draw, []

    def second_blows_up(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise SimulationError("closed loop 'first_order': signal 'x' is NaN at t = 0.1 s")
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_search, "check_draw", second_blows_up)
    assert main(["sweep", FIRST_ORDER, "--samples", "3", "--t-final", "0.2", "--json"]) == 1
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # the blow-up line went to stderr
    assert summary["blow_ups"] == 1 and "is NaN" in captured.err
