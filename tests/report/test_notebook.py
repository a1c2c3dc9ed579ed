"""The notebook face: every object's repr is well-formed HTML, LaTeX or PNG, and the walkthrough runs."""

from __future__ import annotations

import runpy
from html.parser import HTMLParser
from pathlib import Path

import pytest
from pylatexenc.latexwalker import LatexWalker

import dzsym

pytestmark = [pytest.mark.solver, pytest.mark.simulation]

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
VOID = {"br", "img", "hr", "meta", "link", "input", "mspace"}


class _Balance(HTMLParser):
    def __init__(self):
        super().__init__()
        self.stack, self.errors = [], []

    def handle_starttag(self, tag, attrs):
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack.pop() != tag:
            self.errors.append(tag)


def _well_formed(html: str) -> bool:
    parser = _Balance()
    parser.feed(html)
    parser.close()
    return not parser.errors and not parser.stack


@pytest.fixture(scope="module")
def case():
    return dzsym.load_case(str(EXAMPLES / "first_order.py"))


def test_case_verdict_and_derivation_show_themselves(case):
    assert _well_formed(case._repr_html_()) and "F1-no-gain" in case._repr_html_()
    latex = case.derivations[0]._repr_latex_()
    assert latex.startswith("$$") and r"\dot V" in latex
    LatexWalker(latex.strip("$"), tolerant_parsing=False).get_latex_nodes()
    for verdict in dzsym.verify(case):
        html = verdict._repr_html_()
        assert _well_formed(html) and "<math" in html and verdict.claim_id in html
        if verdict.verdict == "refuted":
            assert "re-evaluated exactly" in html


def test_a_run_shows_itself_as_a_png(case):
    run = dzsym.simulate(case.loop, t_final=0.2, dt=1e-4, compiled=False)
    assert run._repr_png_().startswith(b"\x89PNG")


def test_the_walkthrough_runs_as_written():
    namespace = runpy.run_path(str(EXAMPLES / "walkthrough.py"))
    assert namespace["results"] and all(r.holds for r in namespace["results"].values())
    assert namespace["linear"].A.shape == (3, 3)


def test_a_sweep_shows_itself_as_html(case):
    result = dzsym.run_sweep(case, samples=2, seed=0, t_final=0.2)
    html = result._repr_html_()
    assert _well_formed(html) and "dzsym simulate" in html and result.outcome in html
