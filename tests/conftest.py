"""Test tiers and hypothesis profiles.

Tiers are markers (see pyproject.toml): the default run is complete and quick; ``--thorough``
adds the ``slow`` sweeps and switches hypothesis to its ``thorough`` profile.
Profiles: ``dev`` (default), ``ci`` (set by CI=true), ``thorough``; ``DZSYM_PROFILE`` overrides.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("dev", max_examples=30, deadline=None)
settings.register_profile(
    "ci", max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("thorough", max_examples=400, deadline=None)


def pytest_addoption(parser):
    parser.addoption("--thorough", action="store_true", help="run slow sweeps with many examples")


def pytest_configure(config):
    if config.getoption("--thorough"):
        profile = "thorough"
    else:
        profile = os.environ.get("DZSYM_PROFILE") or ("ci" if os.environ.get("CI") == "true" else "dev")
    settings.load_profile(profile)


def pytest_collection_modifyitems(config, items):
    if config.getoption("--thorough"):
        return
    skip = pytest.mark.skip(reason="slow sweep: run with --thorough")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
