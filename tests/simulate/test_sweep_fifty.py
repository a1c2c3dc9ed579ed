"""The README's sweep, ``dzsym sweep NAME --samples 50`` (seed 0), on every bundled law and the tour's law."""

from __future__ import annotations

from pathlib import Path

import pytest

from dzsym.cli import main

TOUR_LAW = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")
# Theorem 2's `dissipation` is attained with equality along draws that stay in the boundary layer (its
# observer term at the largest Q_z that A3 allows), so its margin there is the run's one-signed numerical
# error: inconclusive, exit 2 (docs/FINDINGS.md, finding 15). Strict: the day it passes, this mark goes.
ZERO_ROOM = pytest.mark.xfail(strict=True, reason="theorem 2's dissipation has no room inside the boundary "
                              "layer: inconclusive (docs/FINDINGS.md, finding 15)")


@pytest.mark.slow
@pytest.mark.simulation
@pytest.mark.parametrize("target", ["wang2004", "sato2005", "jasim_t1", pytest.param("jasim_t2", marks=ZERO_ROOM),
                                    TOUR_LAW], ids=["wang2004", "sato2005", "jasim_t1", "jasim_t2", "first_order"])
def test_fifty_draws_of_seed_zero_pass(target, capsys):
    code = main(["sweep", target, "--samples", "50"])
    out = capsys.readouterr().out
    assert code == 0, out[-2000:]
