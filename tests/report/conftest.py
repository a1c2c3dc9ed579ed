"""Fixtures of the report tests: a small results dictionary built from real verdicts and a real run."""

from __future__ import annotations

import os
import shutil
import subprocess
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


#: How the browser tests start Debian's Chromium: headless, with nothing that reaches the network.
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars")


class Chromium:
    """Debian's headless Chromium, run with :data:`CHROMIUM_FLAGS` and a fresh profile."""

    def __init__(self, path):
        self.path = path

    def run(self, tmp_path, *args):
        command = [self.path, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}", *args]
        result = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
        assert result.returncode == 0, result.stderr[-2000:]
        return result


@pytest.fixture(scope="session")
def chromium():
    """Debian's Chromium (skip without it; under CI, fail: ``.ci/run`` installs it)."""
    found = shutil.which("chromium") or (os.path.exists("/usr/bin/chromium") and "/usr/bin/chromium")
    if not found:
        message = "headless Chromium is not installed (Debian: apt-get install chromium)"
        if os.environ.get("CI") == "true":
            pytest.fail(message + "; .ci/run should have installed it")
        pytest.skip(message)
    return Chromium(found)
