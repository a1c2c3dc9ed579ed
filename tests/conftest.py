"""Test tiers and hypothesis profiles.

Tiers are markers (see pyproject.toml): the default run is complete and quick; ``--thorough``
adds the ``slow`` sweeps and switches hypothesis to its ``thorough`` profile.
Profiles: ``dev`` (default), ``ci`` (set by CI=true), ``thorough``; ``DZSYM_PROFILE`` overrides.
``dev`` and ``ci`` are derandomized with no example database (reproducible on every machine);
``thorough`` explores at random.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

# dev (the README's test command) and ci are derandomized and keep no example database, so the
# default run draws the same examples on every machine and never replays a failure found elsewhere;
# random exploration (with the database, so a failure it finds is replayed) is the thorough profile's,
# and ``dzsym sweep``'s.
settings.register_profile("dev", max_examples=30, deadline=None, derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile(
    "ci", max_examples=40, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("thorough", max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])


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
