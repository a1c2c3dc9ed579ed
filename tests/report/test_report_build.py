"""The report built from a small results dictionary: HTML, Markdown, JSON round trip, formulas, statuses."""

from __future__ import annotations

import json

import pytest
import sympy as sp

pytestmark = [pytest.mark.solver, pytest.mark.simulation]


def test_html_is_self_contained_with_table_formulas_and_plots(small_results):
    from dzsym.report.html import render_html

    page = render_html(small_results)
    assert page.startswith("<!DOCTYPE html>")
    assert 'class="verdicts"' in page and "S1-eq21" in page
    assert page.count('<math xmlns="http://www.w3.org/1998/Math/MathML"') >= 3 * 3  # V', W, V' - W per claim
    assert 'src="data:image/png;base64,' in page
    assert "<script" not in page and "http://" not in page.replace("http://www.w3.org/1998/Math/MathML", "")
    assert "https://" not in page
    assert "Counterexample" in page  # S1-eq21 is refuted with a confirmed point


def test_markdown_has_table_latex_and_figure_links(small_results):
    from dzsym.report.markdown import figure_files, render_markdown

    text = render_markdown(small_results)
    assert "| claim | derivation |" in text
    assert "$$\\dot V = " in text
    assert "](figures/properties_V.png)" in text
    assert set(figure_files(small_results)) == {"properties_V.png"}


def test_write_and_read_back(small_results, tmp_path):
    from dzsym.report.build import read_results, write_report
    from dzsym.report.html import render_html

    paths = write_report(small_results, tmp_path / "out")
    assert paths["html"].stat().st_size > 10_000
    assert paths["figures"][0].read_bytes().startswith(b"\x89PNG")
    again = read_results(paths["json"])
    assert again == json.loads(json.dumps(small_results))
    assert render_html(again) == render_html(small_results)


def test_report_command_rebuilds_from_results(small_results, tmp_path, capsys):
    from dzsym.cli import main
    from dzsym.report.build import write_report

    paths = write_report(small_results, tmp_path / "first")
    code = main(["report", "--from", str(paths["json"]), "--out", str(tmp_path / "second"), "--json"])
    assert code == small_results["exit_code"] == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "pass"
    assert "formulas" not in json.dumps(summary) and "figures" not in summary["sections"]["properties"]
    assert (tmp_path / "second" / "report.html").is_file()


def test_unreadable_results_are_a_usage_error(tmp_path, capsys):
    from dzsym.cli import main

    bad = tmp_path / "results.json"
    bad.write_text("{not json")
    assert main(["report", "--from", str(bad), "--out", str(tmp_path)]) == 64
    assert "is not JSON" in capsys.readouterr().err
    assert main(["report", "--from", str(tmp_path / "none.json"), "--out", str(tmp_path)]) == 64


def test_exit_code_follows_the_worst_section(small_results):
    from dzsym.pipeline import combine_status, exit_code

    assert combine_status(["pass", "skipped"]) == "pass"
    assert combine_status(["pass", "unknown"]) == "unknown"
    assert combine_status(["unknown", "FAIL", "pass"]) == "FAIL"
    assert exit_code(small_results) == 0
    assert exit_code({**small_results, "status": "unknown"}) == 2
    assert exit_code({**small_results, "status": "FAIL"}) == 1


def test_a_stale_generated_folder_fails(tmp_path):
    from dzsym.load import bundled_cases
    from dzsym.pipeline import check_generated

    (tmp_path / "wang2004").mkdir()
    (tmp_path / "wang2004" / "left_over.c").write_text("/* old */\n")
    cases = bundled_cases()
    section = check_generated(cases, tmp_path)
    assert section["status"] == "FAIL"
    assert "wang2004/left_over.c (not generated: remove it)" in section["stale"]
    assert any(entry.endswith("(missing)") for entry in section["stale"])
    assert check_generated(cases, tmp_path / "absent")["status"] == "unknown"


def test_check_with_sections_skipped_writes_a_report(tmp_path, capsys):
    from dzsym.cli import main

    out = tmp_path / "report"
    code = main(["check", "--out", str(out), "--skip", "verify", "--skip", "weakest", "--skip", "experiments",
                 "--skip", "properties"])
    assert code == 0
    printed = capsys.readouterr()
    assert "generated" in printed.out and "[generated 1/1] fresh" in printed.err
    assert {p.name for p in out.iterdir()} >= {"report.html", "report.md", "results.json", "figures"}


@pytest.mark.parametrize("argv", [["check", "--draws", "0"], ["check", "--timeout", "0"]])
def test_bad_options_are_usage_errors(argv, tmp_path):
    from dzsym.cli import main

    assert main([*argv, "--out", str(tmp_path)]) == 64


def test_formulas_escape_relations_and_draw_accents():
    from dzsym.derive.formulas import formula_latex, formula_mathml
    from dzsym.model.filtered_error import sat

    x, psihat, k_star = sp.Symbol("x"), sp.Symbol("Psihat_1"), sp.Symbol("k_star")
    mathml = formula_mathml(sp.Piecewise((psihat * x, x < 1), (0, True)) + k_star * sat(x))
    assert "<mo>&lt;</mo>" in mathml and "<mo><</mo>" not in mathml
    assert '<mover accent="true"><mi>\u03a8</mi><mo>^</mo></mover>' in mathml
    assert "<mtable" in mathml and "otherwise" in mathml
    assert "<msup><mi>k</mi><mi>*</mi></msup>" in mathml
    assert formula_latex(sat(x) ** 2) == r"\operatorname{sat}\left(x\right)^{2}"
