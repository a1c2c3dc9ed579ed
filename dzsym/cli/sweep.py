"""``dzsym sweep``: random dead zones and initial states of a law, the worst case of each claimed property."""

from __future__ import annotations

import argparse

from dzsym.cli.simulate import add_preset, positive
from dzsym.cli.sweep_cluster import EPILOG, add_options, check_options
from dzsym.cli.sweep_cluster import run as run_chunked
from dzsym.errors import ModelError
from dzsym.load import load_case

__all__ = ["register", "run"]


def register(commands) -> None:
    parser = commands.add_parser(
        "sweep", help="random dead zones inside the law's bounds: worst case of each claimed property",
        description="Run N random draws of a law (b_r, b_l, m inside its known dead-zone bounds, initial\n"
        "states in its box, estimates in their sets) and report the worst case of each claimed property,\n"
        "with the command that replays it.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym sweep jasim_t1 --samples 20\n  dzsym sweep wang2004 --samples 5 --t-final 1 --seed 3\n"
        "  dzsym sweep my_law.py --samples 50\n"
        "  dzsym sweep wang2004 --samples 2000 --t-final 0.5 --workers 2 --store w.sweep\n"
        "  dzsym sweep wang2004 --samples 2000 --t-final 0.5 --workers 2 --store w.sweep --resume\n\n"
        + EPILOG + "\n\n"
        "exit codes: 0 every property held on every draw, 1 a draw violated one or blew up, 64 bad input,\n"
        "130 interrupted (the finished chunks are in the store).",
    )
    parser.add_argument("target", metavar="NAME|FILE")
    parser.add_argument("--samples", type=int, default=10, help="number of random draws")
    parser.add_argument("--t-final", type=float, default=None, help="simulated seconds per draw")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random draws (reproducible)")
    add_preset(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout (the rest on stderr)")
    add_options(parser)
    parser.set_defaults(handler=run)


def run(args) -> int:
    if args.samples < 1:
        raise ModelError(f"--samples {args.samples} must be >= 1")
    if args.seed < 0:
        raise ModelError(f"--seed {args.seed} must be >= 0")
    if args.t_final is not None:
        positive("--t-final", args.t_final)
    check_options(args)
    case = load_case(args.target)
    return run_chunked(args, case)
