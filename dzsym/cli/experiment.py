"""``dzsym experiment``: reproduce a paper's figures at their full horizon and print measured beside reported."""

from __future__ import annotations

import argparse

from dzsym.cli.options import output_folder, positive
from dzsym.errors import ModelError
from dzsym.experiments.common import METHODS
from dzsym.load import bundled_experiments
from dzsym.status import EXIT_OK

__all__ = ["register", "run"]


def register(commands) -> None:
    parser = commands.add_parser(
        "experiment", help="reproduce a paper's experiments (figures and envelopes) at full length",
        description="Run one of the papers' experiments (paper001: Figs. 4-11, laws W and S, 50 s;\n"
        "paper000: Figs. 2-5, theorems 1 and 2, 12 s), save its figures as PNG and print the measured\n"
        "envelopes beside those the paper reports.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym experiment paper001 --out out/001\n  dzsym experiment paper000 --t-final 6\n\n"
        "exit codes: 0 ran, 1 a run blew up, 64 bad input.",
    )
    parser.add_argument("name", metavar="NAME", help="paper001 or paper000")
    parser.add_argument("--out", default="experiments-out", help="folder for the PNG figures")
    parser.add_argument("--t-final", type=float, default=None, help="simulated seconds (default: the paper's)")
    parser.add_argument("--method", choices=METHODS, default="adaptive",
                        help="the compiled adaptive integrator with events (default) or fixed-step RK4 at the "
                        "papers' step, dt = 1e-4")
    parser.set_defaults(handler=run)


def run(args) -> int:
    experiments = {e.name: e for e in bundled_experiments()}
    if args.name not in experiments:
        raise ModelError(f"no experiment {args.name!r}; there are {', '.join(experiments)}")
    if args.t_final is not None:
        positive("--t-final", args.t_final)
    output_folder("--out", args.out)  # before the runs: the figures must have somewhere to go
    options = {"method": args.method} | ({} if args.t_final is None else {"t_final": args.t_final})
    result = experiments[args.name].run(**options)
    for path in result.save(args.out):
        print(f"wrote {path}")
    print(result.table())
    return EXIT_OK
