"""``dzsym mutate``: the mutation score of a law: which stage (proof, properties, sweep) kills each plausible edit."""

from __future__ import annotations

import argparse
import json
import sys

from dzsym.cli.options import (MAX_SEED, TIMEOUT_WHY, add_run_options, count, default_jobs, jobs, positive,
                               with_run_options, writable)
from dzsym.errors import ModelError
from dzsym.files import atomic_write_text
from dzsym.load import load_case
from dzsym.mutate import STAGES, percent, run_mutants
from dzsym.prove.check import MAX_QUERY_TIMEOUT, ProverSettings
from dzsym.status import EXIT_FAILED, EXIT_OK
from dzsym.testing.properties import CHECK_METHODS

__all__ = ["register", "run", "format_report", "format_markdown"]

#: Column widths of the text table: each stage's name or its longest outcome (``survived``).
WIDTHS = {stage: max(len(stage), 8) for stage in STAGES}


def register(commands) -> None:
    parser = commands.add_parser(
        "mutate", help="mutation score: which stage kills each plausible edit of the law",
        description="Apply a catalogue of plausible edits to a law (flipped signs, gains scaled by 1/2 and 2,\n"
        "s for s_eps, dropped terms, removed projections, zeroed design values), rebuild proof and loop\n"
        "from each edited law, and run the proof, the property checks along runs, the claimed rate at\n"
        "sampled states, and a short sweep on it.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym mutate first_order.py\n  dzsym mutate wang2004 --operator flip --json\n\n"
        "A kill along a run counts only on a draw where the unmutated law, run on the same draw, holds; an\n"
        "edit that matches nothing is 'not applied', one no check can tell from the law 'equivalent' (with\n"
        "its reason); neither is scored. The mutants' compiled libraries leave the cache when the run ends.\n\n"
        "exit codes: 0 every mutant that changes the loop is killed by some stage, 1 some survive, 64 bad input.",
    )
    parser.add_argument("target", metavar="NAME|FILE")
    parser.add_argument("--operator", action="append", default=[],
                        choices=("flip", "scale", "swap", "drop", "unproject", "zero"),
                        help="only mutants of this operator (repeatable)")
    parser.add_argument("--draws", type=int, default=2, help="random draws of the properties and states stages, besides the 3 edge draws "
                        "(default 2)")
    parser.add_argument("--samples", type=int, default=3, help="random draws of the sweep stage (default 3)")
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds per solver query (default 20)")
    parser.add_argument("--jobs", type=int, default=default_jobs(), metavar="N",
                        help="mutants run in N processes (default: one per core)")
    parser.add_argument("--method", choices=CHECK_METHODS, default="adaptive",
                        help="how the properties stages run the mutant and the law: the compiled adaptive "
                        "integrator (default) or fixed-step RK4 at --dt; the sweep stage runs as dzsym sweep does")
    parser.add_argument("--first-kill", action="store_true", help="stop at the first stage that kills a mutant")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--markdown", action="store_true", help="print the report as a Markdown table")
    parser.add_argument("--write", metavar="JSON", help="also write the report as JSON to this file")
    add_run_options(parser)
    parser.set_defaults(handler=run)


def format_report(report) -> str:
    """The table of a :class:`~dzsym.mutate.MutationReport`: one row a mutant, then the scores."""
    lines = [f"{report.case}: {len(report.outcomes)} mutants, {len(report.equivalents)} equivalent, "
             f"{len(report.not_applied)} not applied, in {report.seconds:.0f} s", "",
             f"  {'mutant':<12} " + " ".join(f"{s:<{WIDTHS[s]}}" for s in STAGES) + " edit"]
    for o in report.outcomes:
        if o.not_applied:
            lines.append(f"  {o.id:<12} not applied ({o.not_applied}): {o.description}")
            continue
        if o.equivalent:
            lines.append(f"  {o.id:<12} equivalent ({o.equivalent}): {o.description}")
            continue
        lines.append(f"  {o.id:<12} " + " ".join(f"{o.stages[s]:<{WIDTHS[s]}}" for s in STAGES) + f" {o.description}")
    lines.append("")
    lines.append("  killed by: " + ", ".join(f"{s} {percent(report.score(s))}" for s in STAGES)
                 + f"; any stage {percent(report.score())}")
    lines.append(f"  properties alone (runs or sampled states): {percent(report.simulation_score)} of the "
                 f"{len(report.runnable)} mutants whose loop can run; runs alone "
                 f"{percent(report.score('properties', runnable=True))}")
    for o in report.survivors:
        lines.append(f"  survivor {o.id}: {o.description} ({'; '.join(f'{k}: {v}' for k, v in o.details.items())})")
    return "\n".join(lines)


def format_markdown(report) -> str:
    """The report as a Markdown section: one row a mutant (stages and edit), then the scores and survivors."""
    lines = [f"### {report.case}", "",
             f"{len(report.outcomes)} mutants, {len(report.equivalents)} equivalent, {len(report.not_applied)} not "
             "applied, "
             f"{len(report.survivors)} surviving; killed by inputs {percent(report.score('inputs'))}, proof "
             f"{percent(report.score('proof'))}, properties along runs {percent(report.score('properties'))}, "
             f"the rate at sampled states {percent(report.score('states'))}, sweep "
             f"{percent(report.score('sweep'))}, a harsher run of the survivors {percent(report.score('harsh'))}, "
             f"any stage {percent(report.score())} ({report.seconds:.0f} s); properties alone (runs or states) "
             f"{percent(report.simulation_score)} of the {len(report.runnable)} whose loop can run, runs alone "
             f"{percent(report.score('properties', runnable=True))}.", "",
             "| mutant | edit | " + " | ".join(STAGES) + " | survived |",
             "|---|---|" + "---|" * len(STAGES) + "---|"]
    for o in report.outcomes:
        if o.not_applied:
            lines.append(f"| {o.id} | {o.description} | not applied: {o.not_applied} |" + " |" * len(STAGES))
        elif o.equivalent:
            lines.append(f"| {o.id} | {o.description} | equivalent: {o.equivalent} |" + " |" * len(STAGES))
        else:
            lines.append(f"| {o.id} | {o.description} | " + " | ".join(o.stages[s] for s in STAGES)
                         + f" | {'yes' if not o.killed else ''} |")
    return "\n".join(lines)


def run(args) -> int:
    for option, value in (("--draws", args.draws), ("--samples", args.samples)):
        count(option, value, most=MAX_SEED, why="a draw's index is a 64-bit integer")
    jobs("--jobs", args.jobs)
    # A timeout of nan, inf, 0 or below would make every proof unknown: a score of proof 0% that is not the law's.
    positive("--timeout", args.timeout, most=MAX_QUERY_TIMEOUT, why=TIMEOUT_WHY)
    if args.write:
        writable("--write", args.write)  # before the mutants run: a bad path must not cost the whole run
    case = with_run_options(load_case(args.target), args)
    chosen = set(args.operator)

    def progress(outcome):
        verdict = "not applied" if outcome.not_applied else "equivalent" if outcome.equivalent else (
            "killed" if outcome.killed else "SURVIVED")
        print(f"[mutate] {outcome.id}: {verdict} ({outcome.seconds:.1f} s) {outcome.description}",
              file=sys.stderr, flush=True)

    report = run_mutants(case, draws=args.draws, samples=args.samples,
                         settings=ProverSettings(query_timeout=args.timeout), every_stage=not args.first_kill,
                         select=(lambda m: m.operator in chosen) if chosen else None, progress=progress,
                         jobs=args.jobs, method=args.method)
    data = report.as_dict()
    if args.json:  # printed first: the report is on stdout even if --write fails after all
        print(json.dumps(data, indent=1))
    elif args.markdown:
        print(format_markdown(report))
    else:
        print(format_report(report))
    if args.write:
        sys.stdout.flush()
        try:
            atomic_write_text(args.write, json.dumps(data, indent=1))
        except OSError as error:
            raise ModelError(f"--write {args.write!r} could not be written ({error.strerror or error}); the "
                             "report is on stdout above") from None
    return EXIT_OK if not report.survivors else EXIT_FAILED
