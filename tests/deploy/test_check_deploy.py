"""`dzsym check --deploy`: per law, the float32 command error and verdicts and the largest sample period."""

from __future__ import annotations

from pathlib import Path

import pytest

from dzsym.codegen.build import find_c_compiler
from dzsym.load import load_case
from dzsym.pipeline import DEPLOY_MONITOR_DRAWS, DEPLOY_PERIOD_DRAWS, OPT_IN, SECTIONS, run_checks
from dzsym.report.html import render_html
from dzsym.report.markdown import render_markdown
from dzsym.testing.sampled import check_sampled

REPOSITORY = Path(__file__).resolve().parents[2]
TOUR_LAW = str(REPOSITORY / "docs" / "examples" / "first_order.py")

pytestmark = [pytest.mark.compiled, pytest.mark.simulation]


@pytest.fixture(scope="module")
def results():
    if find_c_compiler() is None:
        pytest.skip("no C compiler on this machine")
    skip = [name for name in SECTIONS if name not in OPT_IN]
    return run_checks([load_case(TOUR_LAW)], skip=skip, include=("deploy",))


def test_deploy_is_asked_for_and_reports_each_law(results):
    section = results["sections"]["deploy"]
    assert section["status"] == "pass"
    (law,) = section["laws"]
    assert law["name"] == "first_order" and law["t_final"] == 0.5
    assert set(law["float32"]) == set(law["float64"]) and not law["lost_to_float32"]
    assert 0 < law["command"]["at_same_state"] < 1e-4 * law["command"]["scale"]
    kept, broken = law["largest_period"]["kept"], law["largest_period"]["broken"]
    assert 0 < kept < broken and law["largest_period_delay"]["kept"] < kept  # the delay costs period
    assert law["largest_period"]["draws"] == DEPLOY_PERIOD_DRAWS
    monitor = law["monitor"]
    assert monitor["samples"] == DEPLOY_MONITOR_DRAWS and monitor["false_alarms"] == []
    assert set(monitor["out_of_model"]) == {"slope", "break points", "disturbance"}
    assert all(run["fired"] for run in monitor["out_of_model"].values())  # the tour's law detects all three
    # what the section says is what a sampled run at those periods finds
    case = load_case(TOUR_LAW)
    assert check_sampled(case, period=kept, t_final=0.5).outcome == "holds"
    assert check_sampled(case, period=broken, t_final=0.5).outcome != "holds"


def test_deploy_is_in_both_reports(results):
    markdown, html = render_markdown(results), render_html(results)
    assert "On a target: float32 and a sample period: pass" in markdown
    assert "On a target: float32 and a sample period" in html
    for page in (markdown, html):
        assert "0 false alarms on 4 draws; out of the model (slope, break points, disturbance): detected slope, " \
               "break points, disturbance" in page


def test_without_deploy_the_section_says_how_to_ask_for_it():
    skip = [name for name in SECTIONS if name not in OPT_IN]
    section = run_checks([load_case(TOUR_LAW)], skip=skip)["sections"]["deploy"]
    assert section["status"] == "skipped" and "dzsym check --deploy" in section["note"]
