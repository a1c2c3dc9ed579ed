"""The report folder's list of written files and the results' figure names are input (issue 22): a
name that leaves ``--out`` is refused in one line (exit 64), with nothing removed or written."""

from __future__ import annotations

import copy
import json

import pytest

from dzsym.cli import main
from dzsym.report.build import WRITTEN_LIST, write_report


@pytest.mark.parametrize("entry", ["figures/../../precious.txt", "figures/../../../precious.txt"])
def test_report_refuses_a_written_list_that_leaves_its_folder(small_results, tmp_path, capsys, entry):
    out, precious = tmp_path / "report", tmp_path / "precious.txt"
    precious.write_text("mine\n")
    write_report(small_results, out)
    (out / WRITTEN_LIST).write_text(json.dumps(["report.html", entry]))
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    capsys.readouterr()
    assert main(["report", "--out", str(out)]) == 64
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and WRITTEN_LIST in err and "refused" in err
    assert precious.read_text() == "mine\n"
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before  # nothing written either


def test_report_refuses_a_figures_folder_that_links_out(small_results, tmp_path, capsys):
    out, elsewhere = tmp_path / "report", tmp_path / "elsewhere"
    elsewhere.mkdir()
    write_report(small_results, out)
    for figure in (out / "figures").iterdir():
        figure.unlink()
    (out / "figures").rmdir()
    (out / "figures").symlink_to(elsewhere)
    capsys.readouterr()
    assert main(["report", "--out", str(out)]) == 64
    assert "symbolic link" in capsys.readouterr().err
    assert list(elsewhere.iterdir()) == []


def test_a_figure_name_from_the_results_never_becomes_a_path_outside(small_results, tmp_path):
    from dzsym.errors import UnsafePathError

    results = copy.deepcopy(small_results)
    figures = results["sections"]["properties"]["figures"]
    figures["../../escaped"] = next(iter(figures.values()))
    with pytest.raises(UnsafePathError, match="escaped"):
        write_report(results, tmp_path / "report")
    assert not (tmp_path / "escaped.png").exists()
    assert not (tmp_path / "report" / "report.html").exists()
