"""``dzsym sweep``: random dead zones and initial states of a law, the worst case of each claimed property."""

from __future__ import annotations

import argparse
import json
import sys

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from dzsym.cli.simulate import add_preset, positive
from dzsym.errors import ModelError
from dzsym.load import load_case
from dzsym.status import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from dzsym.sweep.local import run_sweep

__all__ = ["register", "run"]


def register(commands) -> None:
    parser = commands.add_parser(
        "sweep", help="random dead zones inside the law's bounds: worst case of each claimed property",
        description="Run N random draws of a law (b_r, b_l, m inside its known dead-zone bounds, initial\n"
        "states in its box, estimates in their sets) and report the worst case of each claimed property,\n"
        "with the command that replays it.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym sweep jasim_t1 --samples 20\n  dzsym sweep wang2004 --samples 5 --t-final 1 --seed 3\n"
        "  dzsym sweep my_law.py --samples 50\n\n"
        "exit codes: 0 every property held on every draw, 1 a draw violated one or blew up, 64 bad input.",
    )
    parser.add_argument("target", metavar="NAME|FILE")
    parser.add_argument("--samples", type=int, default=10, help="number of random draws")
    parser.add_argument("--t-final", type=float, default=None, help="simulated seconds per draw")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random draws (reproducible)")
    add_preset(parser)
    parser.add_argument("--json", action="store_true", help="print the worst cases as JSON")
    parser.set_defaults(handler=run)


def run(args) -> int:
    if args.samples < 1:
        raise ModelError(f"--samples {args.samples} must be >= 1")
    if args.seed < 0:
        raise ModelError(f"--seed {args.seed} must be >= 0")
    if args.t_final is not None:
        positive("--t-final", args.t_final)
    case = load_case(args.target)
    stream = sys.stderr if args.json else sys.stdout
    live = sys.stderr.isatty()
    bar = Progress(TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                   TextColumn("{task.fields[worst]}"), console=Console(stderr=True), disable=not live)
    worst = {"margin": float("-inf")}

    def progress(index, draw, outcome):
        if isinstance(outcome, Exception):
            print(f"  draw {index}: {outcome}", file=stream)
        else:
            worst["margin"] = max([worst["margin"], *(r.measured - r.allowed for r in outcome.values())])
        bar.update(task, completed=index + 1, worst=f"worst margin {worst['margin']:.3g}")
        if not live and (index + 1) % max(1, args.samples // 10) == 0:
            print(f"[sweep {index + 1}/{args.samples}] worst margin so far {worst['margin']:.3g}",
                  file=sys.stderr, flush=True)

    with bar:
        task = bar.add_task("sweep", total=args.samples, worst="")
        result = run_sweep(case, samples=args.samples, seed=args.seed, t_final=args.t_final, preset=args.preset,
                           progress=progress)
    if args.json:
        print(json.dumps({
            "name": case.name, "samples": result.samples, "done": result.done, "interrupted": result.interrupted,
            "seed": result.seed, "t_final": result.t_final, "blow_ups": len(result.blow_ups),
            "worst": {k: {"holds": w.result.holds, "measured": w.result.measured, "allowed": w.result.allowed,
                          "draw": w.draw.index, "parameters": w.draw.parameters,
                          "initial_state": w.draw.initial_state, "replay": w.draw.replay(args.target, result.t_final)}
                      for k, w in result.worst.items()},
        }, indent=2))
    else:
        print(f"{case.name}: {result.done} of {result.samples} draws (seed {result.seed}), t_final="
              f"{result.t_final:g} s, {len(result.blow_ups)} blow-ups; worst case of each property:")
        for worst in result.worst.values():
            print(f"  {worst.result}\n      draw {worst.draw.index}; replay: "
                  f"{worst.draw.replay(args.target, result.t_final)}")
    if result.interrupted:
        print(f"dzsym sweep: interrupted after {result.done} of {result.samples} draws; the worst cases above "
              "are those of the finished draws (the same --seed replays them)", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if result.holds else EXIT_FAILED
