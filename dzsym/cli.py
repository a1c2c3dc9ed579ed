"""The ``dzsym`` command line."""

from __future__ import annotations

import argparse
import sys

__all__ = ["main"]

EXIT_OK, EXIT_FAILED, EXIT_UNKNOWN, EXIT_USAGE = 0, 1, 2, 64


def _cmd_list(args) -> int:
    from dzsym.model.conditions import design_checks
    from dzsym.model.examples import bundled_examples

    worst = EXIT_OK
    for example in bundled_examples().values():
        plant = example.plant
        print(f"{example.name}  ({type(plant).__name__}, n = {plant.order}; {example.source})")
        for result in design_checks(example):
            print(f"  [{result.status:>8}] {result.name}: {result.statement}")
            if result.detail:
                print(f"             {result.detail}")
        print()
    return worst


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dzsym",
        description="Check, compile and test adaptive control laws for plants with an unknown dead zone.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym list            bundled models and their design-condition checks\n",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    listing = commands.add_parser(
        "list", help="bundled models and the results of their design-condition checks",
        description="List the bundled example plants and the results of their design-condition checks "
        "(robust gain, HJI, controllability and Lyapunov, observer dissipation, projection sets).",
    )
    listing.set_defaults(handler=_cmd_list)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    from dzsym.errors import DzsymError

    try:
        return args.handler(args)
    except DzsymError as error:
        print(f"dzsym {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
