"""The README's sweep, ``dzsym sweep NAME --samples 50`` (seed 0), on every bundled law and the tour's law.

Theorem 2's runs in the default tier: its sweep is the one a flaw of the integrator's sliding mode once
called violated (docs/FINDINGS.md, finding 15), and it is the quickest (about 3 s with warm caches); the
other four with ``--thorough`` (about 40 s together).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dzsym.cli import main

TOUR_LAW = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")
THOROUGH = pytest.mark.slow


@pytest.mark.simulation
@pytest.mark.parametrize("target", [pytest.param("wang2004", marks=THOROUGH), pytest.param("sato2005", marks=THOROUGH),
                                    pytest.param("jasim_t1", marks=THOROUGH), "jasim_t2",
                                    pytest.param(TOUR_LAW, marks=THOROUGH)],
                         ids=["wang2004", "sato2005", "jasim_t1", "jasim_t2", "first_order"])
def test_fifty_draws_of_seed_zero_pass(target, capsys):
    code = main(["sweep", target, "--samples", "50"])
    out = capsys.readouterr().out
    assert code == 0, out[-2000:]
