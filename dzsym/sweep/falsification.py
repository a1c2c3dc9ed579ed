"""The falsification study: how many simulations each search needs to find a mutant law's violation.

For a case and its mutants (:mod:`dzsym.testing.mutants`), each search (random, targeted) is run
from several seeds with a fixed budget of simulations, stopping at the first run where a property
fails; that run is then rechecked with the finer run (:func:`~dzsym.testing.properties.check_draw`)
so a trial counts as falsifying only when the violation is beyond the numerical error. The correct
law is run over the same budget: every trial of it must find nothing.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass

from dzsym.errors import SimulationError
from dzsym.sweep.search import SEARCHES, search
from dzsym.testing.properties import VIOLATED, check_draw

__all__ = ["Trial", "Row", "falsification_rows", "markdown_table"]


@dataclass(frozen=True)
class Trial:
    """One search from one seed: the simulations up to the confirmed violation (None: none) and its properties."""

    seed: int
    simulations: int | None
    properties: tuple = ()
    candidates: int = 0  # runs that failed on one step but not beyond the numerical error


@dataclass(frozen=True)
class Row:
    """One variant of a law (``correct`` or a mutant) under one search."""

    law: str
    variant: str
    breaks: str
    search: str
    budget: int
    trials: tuple

    @property
    def falsifying(self) -> int:
        return sum(1 for t in self.trials if t.simulations is not None)

    @property
    def median(self) -> float | None:
        found = [t.simulations for t in self.trials if t.simulations is not None]
        return statistics.median(found) if found else None

    @property
    def properties(self) -> tuple:
        seen = []
        for trial in self.trials:
            seen += [p for p in trial.properties if p not in seen]
        return tuple(seen)


def _trial(case, seed, method, budget, t_final) -> Trial:
    confirmed = {}

    def confirm(evaluation) -> bool:
        """A candidate counts when the finer pair confirms it (a blow-up is a violation of boundedness)."""
        if evaluation.error:
            confirmed["properties"] = ("blow-up",)
            return True
        try:
            check = check_draw(case, parameters=evaluation.draw.parameters,
                               initial_state=evaluation.draw.initial_state, t_final=t_final)
        except SimulationError:  # pragma: no cover - the single run did not blow up
            confirmed["properties"] = ("blow-up",)
            return True
        violated = tuple(name for name, r in check.results.items() if r.outcome == VIOLATED)
        confirmed["properties"] = violated
        confirmed["candidates"] = confirmed.get("candidates", 0) + (not violated)
        return bool(violated)

    found = search(case, budget=budget, seed=seed, method=method, t_final=t_final, stop_at_violation=confirm)
    hit = found.evaluations[-1]
    if hit.falsifies and confirmed.get("properties"):
        return Trial(seed, found.simulations, confirmed["properties"], confirmed.get("candidates", 0))
    return Trial(seed, None, (), confirmed.get("candidates", 0))


def falsification_rows(case, mutants, *, seeds: int, budget: int, t_final: float, correct_seeds: int | None = None,
                       progress=None) -> list:
    """Rows of the study for ``case`` (the correct law first) and each :class:`~dzsym.testing.mutants.Mutant`.

    ``correct_seeds`` (default ``seeds``) is the number of trials of the correct law, whose trials
    spend the whole budget and so cost the most.
    """
    variants = [("correct", "nothing", case, correct_seeds or seeds)]
    variants += [(m.id, m.breaks, m.case, seeds) for m in mutants]
    rows = []
    for variant, breaks, law, count in variants:
        for method in SEARCHES:
            trials = tuple(_trial(law, seed, method, budget, t_final) for seed in range(count))
            row = Row(case.name, variant, breaks, method, budget, trials)
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def markdown_table(rows) -> list:
    """The study as Markdown table lines: law, variant, search, trials that falsify, median simulations."""
    lines = [("| law | variant (what it breaks) | search | trials that falsify | median simulations | "
              "properties violated |"), "|---|---|---|---|---|---|"]
    for row in rows:
        median = "-" if row.median is None else f"{row.median:g}"
        variant = row.variant if row.variant == "correct" else f"{row.variant} (breaks {row.breaks})"
        lines.append(f"| {row.law} | {variant} | {row.search} | {row.falsifying} / {len(row.trials)} | {median} | "
                     f"{', '.join(row.properties) or '-'} |")
    return lines
