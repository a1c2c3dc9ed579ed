"""Fixtures of the report tests: a small results dictionary built from real verdicts and a real run."""

from __future__ import annotations

from dataclasses import replace

import pytest

from dzsym.load import bundled_cases, bundled_generated_root, load_case
from dzsym.pipeline import check_generated, check_properties, results_from_verdicts
from dzsym.prove.suite import verify_case


def short(case, seconds=0.2):
    """``case`` with its property draws cut to ``seconds`` of simulated time."""
    return replace(case, horizons=replace(case.horizons, check=seconds))


@pytest.fixture(scope="session")
def small_results():
    """The fast path to a report: the sato2005 claims (one refuted), generated/ and one short draw per law.

    Real verdicts and a real simulation, not fabricated ones; about 5 s.
    """
    verdicts = verify_case(load_case("sato2005"))
    cases = bundled_cases()
    properties = check_properties([short(case) for case in cases], draws=1)
    return results_from_verdicts(verdicts, sections={"generated": check_generated(cases, bundled_generated_root()),
                                                      "properties": properties})
