"""The ``dzsym`` command line.

Each command lives in the subpackage that owns its idea and exposes ``register(commands)``,
which adds its sub-parser and sets ``handler``; handlers return the exit code:
0 all good, 1 something failed or was refuted, 2 undecided (unknown verdicts), 64 bad usage.
Modules are kept light: a handler imports the heavy machinery it needs when it runs.
"""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_FAILED", "EXIT_UNKNOWN", "EXIT_USAGE"]

EXIT_OK, EXIT_FAILED, EXIT_UNKNOWN, EXIT_USAGE = 0, 1, 2, 64

#: Modules that register a command, in the order ``dzsym --help`` lists them.
COMMAND_MODULES = (
    "dzsym.commands.listing",
    "dzsym.prove.command",
    "dzsym.codegen.command",
    "dzsym.simulate.command",
    "dzsym.report.command",
    "dzsym.benchmarks.command",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dzsym",
        description="Check, compile and test adaptive control laws for plants with an unknown dead zone.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run 'dzsym COMMAND --help' for a command's options and examples.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in COMMAND_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as error:
            if error.name and module_name.startswith(error.name):
                continue  # a command not built yet
            raise
        module.register(commands)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        # argparse exits 2 on bad usage, which is dzsym's "unknown": report usage as 64 instead.
        return EXIT_USAGE if exit_.code == 2 else (exit_.code or EXIT_OK)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    from dzsym.errors import DzsymError, SimulationError

    try:
        return args.handler(args)
    except SimulationError as error:  # a run that blew up is a failed check, not bad usage
        print(f"dzsym {args.command}: failed: {error}", file=sys.stderr)
        return EXIT_FAILED
    except DzsymError as error:
        print(f"dzsym {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
