"""``dzsym sweep``: random dead zones and initial states of a law, the worst case of each claimed property."""

from __future__ import annotations

import argparse
import json
import sys

from dzsym.cli.simulate import add_preset
from dzsym.load import load_case
from dzsym.status import EXIT_FAILED, EXIT_OK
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
    case = load_case(args.target)
    stream = sys.stderr if args.json else sys.stdout

    def progress(index, draw, outcome):
        if isinstance(outcome, Exception):
            print(f"  draw {index}: {outcome}", file=stream)

    result = run_sweep(case, samples=args.samples, seed=args.seed, t_final=args.t_final, preset=args.preset,
                       progress=progress)
    if args.json:
        print(json.dumps({
            "name": case.name, "samples": result.samples, "seed": result.seed, "t_final": result.t_final,
            "blow_ups": len(result.blow_ups),
            "worst": {k: {"holds": w.result.holds, "measured": w.result.measured, "allowed": w.result.allowed,
                          "draw": w.draw.index, "parameters": w.draw.parameters,
                          "initial_state": w.draw.initial_state, "replay": w.draw.replay(args.target, result.t_final)}
                      for k, w in result.worst.items()},
        }, indent=2))
    else:
        print(f"{case.name}: {result.samples} draws (seed {result.seed}), t_final={result.t_final:g} s, "
              f"{len(result.blow_ups)} blow-ups; worst case of each property:")
        for worst in result.worst.values():
            print(f"  {worst.result}\n      draw {worst.draw.index}; replay: "
                  f"{worst.draw.replay(args.target, result.t_final)}")
    return EXIT_OK if result.holds else EXIT_FAILED
