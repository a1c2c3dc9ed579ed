"""The falsification study in small (slow tier): the searches catch every mutant, and no correct law.

docs/FALSIFICATION.md is the full measurement (``python -m dzsym.benchmarks.falsification``, 20
seeds); this runs the same code with 3 seeds per search, so a change that blunts the checks or the
search shows in ``pytest --thorough``.
"""

from __future__ import annotations

import pytest

from dzsym.benchmarks.falsification import design_mutations
from dzsym.load import load_case
from dzsym.sweep.falsification import falsification_rows
from dzsym.testing.mutants import standard_mutants

pytestmark = [pytest.mark.property, pytest.mark.simulation, pytest.mark.slow]

#: Mutants the study measured as found by fewer than 3 of 20 trials of either search (docs/FALSIFICATION.md):
#: not asserted found with 3 seeds.
HARD = {("jasim_t1", "observer correction removed")}


@pytest.mark.parametrize("name", ["wang2004", "sato2005", "jasim_t1", "jasim_t2"])
def test_every_mutant_is_found_and_the_correct_law_is_not(name):
    case = load_case(name)
    rows = falsification_rows(case, standard_mutants(case, design=design_mutations(case)), seeds=3, budget=30,
                              t_final=1.0)
    correct = [r for r in rows if r.variant == "correct"]
    assert correct and all(r.falsifying == 0 for r in correct), [(r.search, r.trials) for r in correct]
    variants = {r.variant for r in rows} - {"correct"}
    assert len(variants) >= 3
    for variant in variants - {v for n, v in HARD if n == name}:
        found = sum(r.falsifying for r in rows if r.variant == variant)
        assert found >= 1, f"{name}: mutant {variant!r} not found by either search in 3 trials each"
