"""Fixtures of the report tests: a small results dictionary built from real verdicts and a real run."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def small_results():
    """The fast path to a report: the sato2005 claims (one refuted), generated/ and one short draw per law.

    Real verdicts and a real simulation, not fabricated ones; about 5 s.
    """
    from dzsym.prove.suite import verify_bundled
    from dzsym.report.results import (
        PROPERTY_HORIZONS,
        check_generated,
        check_properties,
        results_from_verdicts,
    )

    verdicts = verify_bundled("sato2005")
    properties = check_properties(draws=1, horizons={name: 0.2 for name in PROPERTY_HORIZONS})
    return results_from_verdicts(verdicts, sections={"generated": check_generated(), "properties": properties})
