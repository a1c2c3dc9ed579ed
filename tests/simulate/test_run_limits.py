"""Blow-up limits and the step, per case (``Horizons(limits=...)``) and from the command line (``--limit``, ``--dt``)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from dzsym import Horizons
from dzsym.cli import main
from dzsym.errors import ModelError
from dzsym.load import load_case
from dzsym.mutate import _properties, mutants

pytestmark = pytest.mark.simulation

FIRST_ORDER = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_horizons_keep_their_limits_checked_and_hashable():
    horizons = Horizons(dt=1e-4, t_final=1.0, check=0.5, limits={"v": 1e7, "V": 10})
    assert dict(horizons.limits) == {"V": 10.0, "v": 1e7} and hash(horizons) == hash(replace(horizons))
    for bad, match in [({"v": 0}, r"limits\['v'\]=0"), ({"v": float("nan")}, "nan"), ({"v": float("inf")}, "inf"),
                       ({"v": -1.0}, "-1.0"), ({"": 1.0}, "non-empty"), ({"v": True}, "True"), ("v", "dict")]:
        with pytest.raises(ModelError, match=match):
            Horizons(dt=1e-4, t_final=1.0, check=0.5, limits=bad)


BAD = [
    (["simulate", FIRST_ORDER, "--limit", "nope=3"], "'nope' is not a signal of 'first_order'"),
    (["simulate", FIRST_ORDER, "--limit", "V=-1"], "--limit V=-1.0"),
    (["simulate", FIRST_ORDER, "--limit", "V=0"], "--limit V=0.0"),
    (["sweep", FIRST_ORDER, "--limit", "V=nan"], "must be a finite number"),
    (["sweep", FIRST_ORDER, "--limit", "V"], "must be NAME=VALUE"),
    (["sweep", FIRST_ORDER, "--dt", "0"], "--dt 0.0 must be a finite number > 0"),
    (["sweep", FIRST_ORDER, "--dt", "inf"], "--dt inf must be a finite number > 0"),
    (["check", FIRST_ORDER, "--limit", "x=inf"], "must be a finite number"),
    (["check", FIRST_ORDER, "--limit", "zeta=1"], "'zeta' is not a signal of 'first_order'"),
    (["check", FIRST_ORDER, "--dt=-1e-4"], "--dt -0.0001"),
    (["check", "--limit", "zeta=1"], "'zeta' is not a signal of any of 'wang2004', 'sato2005'"),
    (["mutate", FIRST_ORDER, "--limit", "zeta=1"], "'zeta' is not a signal of 'first_order'"),
    (["mutate", FIRST_ORDER, "--dt", "nan"], "--dt nan"),
]


@pytest.mark.parametrize("argv, match", BAD, ids=[" ".join(a[:1] + a[2:]) for a, _ in BAD])
def test_a_bad_limit_or_step_is_one_line_and_exit_64(argv, match, capsys):
    assert main(argv) == 64
    assert match in _one_line(capsys)


def _law_file(tmp_path, limits) -> str:
    """The tour's law, with blow-up limits declared on its horizons (a law file of the user's own)."""
    path = tmp_path / "limited.py"
    path.write_text(
        "import importlib.util\nfrom dataclasses import replace\n"
        f"spec = importlib.util.spec_from_file_location('first_order_base', {FIRST_ORDER!r})\n"
        "base = importlib.util.module_from_spec(spec)\nspec.loader.exec_module(base)\n"
        f"CASE = replace(base.CASE, horizons=replace(base.CASE.horizons, limits={limits!r}))\n")
    return str(path)


def test_the_blow_up_names_the_option_that_widens_the_bound_and_the_option_works(capsys):
    # V(0) is 0.28 from the tour law's initial state: a bound of 0.25 stops the run at once.
    assert main(["simulate", FIRST_ORDER, "--t-final", "0.01", "--limit", "V=0.25"]) == 1
    line = _one_line(capsys)
    assert "signal 'V'" in line and "exceeds its bound 0.25" in line and "--limit V=VALUE" in line
    assert "--dt" in line and "--t-final" in line and "widen limits[" not in line
    assert main(["simulate", FIRST_ORDER, "--t-final", "0.01", "--limit", "V=0.25", "--method", "adaptive"]) == 1
    assert "--limit V=VALUE" in _one_line(capsys)
    assert main(["simulate", FIRST_ORDER, "--t-final", "0.01", "--limit", "V=10"]) == 0


def test_limits_declared_on_the_case_are_kept_and_the_command_line_widens_them(tmp_path, capsys):
    law = _law_file(tmp_path, {"V": 0.25})
    assert dict(load_case(law).horizons.limits) == {"V": 0.25}
    assert main(["simulate", law, "--t-final", "0.01"]) == 1
    assert "exceeds its bound 0.25" in _one_line(capsys)
    assert main(["simulate", law, "--t-final", "0.01", "--limit", "V=10"]) == 0
    capsys.readouterr()
    # A sweep's draws run under the same limits: every draw blows up, and the summary says so.
    assert main(["sweep", law, "--samples", "1", "--t-final", "0.01", "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["blow_ups"] == 1 and summary["limits"] == {"V": 0.25}


def test_the_step_from_the_command_line_is_the_sweeps(capsys):
    assert main(["sweep", FIRST_ORDER, "--samples", "1", "--t-final", "0.02", "--dt", "2e-4", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["dt"] == 2e-4 and "--dt 0.0002" in summary["sweep"]
    assert all("--dt 0.0002" in worst["replay"] for worst in summary["worst"].values())


def test_mutate_runs_the_mutant_and_the_law_under_the_same_limits():
    """With a bound the law's own runs cannot keep, no run of a mutant is evidence against it."""
    case = load_case(FIRST_ORDER)
    tight = replace(case, horizons=replace(case.horizons, limits={"V": 0.01}))
    flipped = next(m for m in mutants(tight) if m.description == "rate of thetahat with the wrong sign")
    outcome, detail = _properties(tight, flipped, 1)
    assert outcome == "survived" and "not evidence" in detail and "exceeds its bound 0.01" in detail
