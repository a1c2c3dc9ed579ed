"""Measure the property checks' teeth: ``python -m dzsym.benchmarks.falsification --out docs/FALSIFICATION.md``.

For every bundled law, its mutants (:func:`dzsym.testing.mutants.standard_mutants`, plus the design
mutations :func:`design_mutations` reads off the law's own parameters and claim values), random and
targeted searches from several seeds over a fixed budget (:mod:`dzsym.sweep.falsification`), and
the table of trials that falsify and median simulations, written as Markdown with the command and
the date.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
import time
from pathlib import Path

from dzsym.load import bundled_cases
from dzsym.sweep.falsification import falsification_rows, markdown_table
from dzsym.testing.mutants import standard_mutants

__all__ = ["design_mutations", "main", "HEADER"]

#: The text above the table in docs/FALSIFICATION.md.
HEADER = (
    "# Falsification: how quickly the property checks catch a broken law",
    "",
    "Each mutant is a bundled law's closed loop transformed so that one hypothesis of its proof fails",
    "(`dzsym/testing/mutants.py`: the update laws' sign flipped or their rates zeroed, the observer's",
    "`s_eps` correction dropped, design values below the weakest robust gain, a projection set that",
    "excludes the true `Phi`, Sato's HJI condition broken). A trial is one search from one seed with a",
    "budget of simulations (one run at the law's `dt` each), stopped at the first run where a property",
    "fails *and* the recheck at `dt` and `dt/2` calls it `violated` (beyond 4x the estimated numerical",
    "error; `dzsym/testing/properties.py`). *Trials that falsify* counts those trials; *median",
    "simulations* is the median, over them, of the simulations the search spent up to the violation",
    "(the rechecks not counted). `random` draws uniformly in the law's dead-zone bounds, state box and",
    "sets; `targeted` (`dzsym/sweep/search.py`) evaluates dead-zone corners and random draws, then runs",
    "Nelder-Mead on the smallest relative margin. The correct laws are run over the same budget and",
    "must falsify nothing.",
    "",
)


def design_mutations(case) -> list:
    """``(label, breaks, values)`` design mutations that apply to ``case``, from its parameters' roles.

    - a robust gain ``k_star``: ``k_star = 0`` and ``epsilon`` a tenth of its design value, so that
      ``k* + k_d eps`` falls below ``max(b_r, -b_l)`` (the weakest condition) for every dead zone
      with ``max(b_r, -b_l) > k_d eps / 10``;
    - an adaptive robust gain with a projection edge ``beta_max``: the edge at half the smallest
      ``b_r``, below ``beta = max(b_r, -b_l)``;
    - a projection edge ``Phi_max``: a quarter of the way from ``Phi_min`` to ``1/m_max``, below ``Phi = 1/m``;
    - Sato's claim values ``gamma_inf``, ``h``: ``delta`` ten times its design value and ``k_d = h``, so
      ``k_d - h + 1/(4 delta) < 1/(4 gamma_inf^2)`` and the HJI condition (13) fails.
    """
    loop = case.loop
    values = {str(p): float(v) for p, v in loop.defaults.items()}
    values.update(case.preset_values().parameters)
    bounds = case.bounds
    out = []
    if "k_star" in values and "epsilon" in values:
        out.append(("robust gain", "k* + k_d eps >= max(b_r, -b_l), the weakest robust gain",
                    {"k_star": 1e-9, "epsilon": values["epsilon"] / 10}))
    if "beta_max" in values:
        out.append(("robust gain", "beta_max >= beta = max(b_r, -b_l)", {"beta_max": float(bounds.b_r[0]) / 2}))
    if "Phi_max" in values and "Phi_min" in values:
        edge = values["Phi_min"] + (1 / float(bounds.m[1]) - values["Phi_min"]) / 4
        out.append(("set excludes the truth", "Phi_max >= Phi = 1/m", {"Phi_max": edge}))
    if {"gamma_inf", "h"} <= set(case.hypothesis_values) and "delta" in values:
        out.append(("HJI condition", "the HJI condition (13)",
                    {"delta": 10 * values["delta"], "k_d": float(case.hypothesis_values["h"])}))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dzsym.benchmarks.falsification", description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=20, help="trials per mutant and search")
    parser.add_argument("--correct-seeds", type=int, default=None, help="trials of each correct law (default --seeds)")
    parser.add_argument("--budget", type=int, default=30, help="simulations per trial")
    parser.add_argument("--t-final", type=float, default=1.0, help="simulated seconds per draw")
    parser.add_argument("--laws", nargs="*", default=None, help="bundled law names (default: all)")
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown here")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    rows = []
    for case in bundled_cases():
        if args.laws and case.name not in args.laws:
            continue
        mutants = standard_mutants(case, design=design_mutations(case))
        rows += falsification_rows(case, mutants, seeds=args.seeds, budget=args.budget, t_final=args.t_final,
                                   correct_seeds=args.correct_seeds,
                                   progress=lambda row: print(markdown_table([row])[-1], file=sys.stderr, flush=True))
    elapsed = time.perf_counter() - started
    command = "python -m dzsym.benchmarks.falsification " + " ".join(argv if argv is not None else sys.argv[1:])
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    measured = (f"Measured {stamp} with `{command.strip()}` ({elapsed:.0f} s on {platform.machine()}, "
                f"{args.seeds} seeds per mutant, {args.correct_seeds or args.seeds} per correct law, budget "
                f"{args.budget} simulations per trial, t_final = {args.t_final:g} s per draw).")
    lines = [*HEADER, measured, "", *markdown_table(rows)]
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
