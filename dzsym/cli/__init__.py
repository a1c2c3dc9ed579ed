"""The ``dzsym`` command line: one module per command, thin, over library functions that take cases.

Each command module exposes ``register(commands)``, which adds its sub-parser and sets ``handler``;
a handler returns the exit code of :data:`dzsym.status.EXIT_CODES`. Every command that works on a
law takes ``NAME|FILE``: a bundled law's name or a law file (:mod:`dzsym.load`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import select
import sys
import traceback
import warnings

from dzsym import interrupts

# First, before the heavy imports: a Ctrl-C from here on stops the command, even one that lands in a
# library's garbage-collector callback, which would otherwise drop it (dzsym.interrupts).
interrupts.install()

import dzsym
from dzsym.codegen.config import default_cache_directory
from dzsym.errors import DzsymError, SimulationError
from dzsym.status import (
    EXIT_FAILED,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_STDOUT_CLOSED,
    EXIT_UNKNOWN,
    EXIT_USAGE,
)

__all__ = [
    "EXIT_CODES_HELP",
    "EXIT_FAILED",
    "EXIT_INTERNAL",
    "EXIT_OK",
    "EXIT_UNKNOWN",
    "EXIT_USAGE",
    "build_parser",
    "main",
]

#: The module that registers each command, in the order ``dzsym --help`` lists them. A command's module
#: is imported only when that command runs (all of them for ``dzsym --help`` or an unknown command):
#: each pulls in its own stack (z3 and cvc5 for verify, Dask and pyarrow for sweep, the peers of
#: bench, python-control for check), and ``dzsym simulate`` should not wait seconds for the others'.
#: These are ordinary edges of the house (tests/unit/test_structure.py reads this table as imports).
COMMAND_MODULES = {
    "list": "dzsym.cli.listing",
    "verify": "dzsym.cli.verify",
    "certificate": "dzsym.cli.certificate",
    "generate": "dzsym.cli.generate",
    "simulate": "dzsym.cli.simulate",
    "sweep": "dzsym.cli.sweep",
    "check": "dzsym.cli.check",
    "report": "dzsym.cli.check",
    "mutate": "dzsym.cli.mutate",
    "experiment": "dzsym.cli.experiment",
    "bench": "dzsym.cli.bench",
}

EXIT_CODES_HELP = """exit codes (every command):
  0    everything passes
  1    something failed: a claim refuted (or an expected refutation proved), a property
       violated, a run that blew up, generated code stale, a design condition violated
  2    something is undecided (unknown) and nothing failed
  64   bad input: the message names the option or field and its value
  70   an internal error of dzsym (a bug: rerun with --debug and report the traceback)
  130  interrupted (Ctrl-C): what was finished is kept, and the message says where
  141  stdout was closed before the output was written (dzsym verify | head -0), as a
       program that SIGPIPE stopped: no result is claimed"""


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of ``command`` alone (a known command's name: its module only)."""
    parser = argparse.ArgumentParser(
        prog="dzsym",
        description="Check, compile and test adaptive control laws for plants with an unknown dead zone.\n"
        "NAME is a bundled law (wang2004, sato2005, jasim_t1, jasim_t2); FILE a law file of your own.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run 'dzsym COMMAND --help' for a command's options and examples.\n\n" + EXIT_CODES_HELP,
    )
    parser.add_argument("--version", action="version", version=f"dzsym {dzsym.__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    names = [command] if command in COMMAND_MODULES else list(COMMAND_MODULES)
    for module in dict.fromkeys(COMMAND_MODULES[name] for name in names):  # check.py registers two commands
        importlib.import_module(module).register(commands)
    return parser


def _command_named(argv) -> str | None:
    """The command ``argv`` runs: its first word that is not an option (dzsym's own options take no value)."""
    for token in argv:
        if token == "--":
            return None
        if not token.startswith("-"):
            return token
    return None


def main(argv=None) -> int:
    interrupts.install()
    try:
        with warnings.catch_warnings():  # a warning is one line on stderr, as an error is
            warnings.showwarning = _warning_line
            return _main(sys.argv[1:] if argv is None else list(argv))
    finally:
        if "hypothesis.configuration" in sys.modules:
            sys.modules["hypothesis.configuration"].set_hypothesis_home_dir(None)


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"dzsym: {category.__name__}: {message}", file=sys.stderr if file is None else file)


def _keep_hypothesis_files_in_the_cache() -> None:
    """dzsym's own use of hypothesis (the falsifier, the property draws) keeps its files in dzsym's cache
    folder, not in a .hypothesis/ of the user's working directory; the default comes back after the command.

    Only where the command's modules imported hypothesis (dzsym imports it at module level, never inside a
    function): importing it costs a third of a second that ``dzsym simulate`` does not need.
    """
    if "hypothesis" in sys.modules:
        from hypothesis.configuration import set_hypothesis_home_dir

        set_hypothesis_home_dir(str(default_cache_directory().parent / "hypothesis"))


def _main(argv) -> int:
    parser = build_parser(_command_named(argv))
    _keep_hypothesis_files_in_the_cache()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        # argparse exits 2 on bad usage, which is dzsym's "unknown": report usage as 64 instead.
        return EXIT_USAGE if exit_.code == 2 else (exit_.code or EXIT_OK)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    interrupts_before = interrupts.received()
    try:
        code = args.handler(args)
        sys.stdout.flush()  # a closed stdout shows now, not in the interpreter's last flush
        return code
    except SimulationError as error:  # a run that blew up is a failed check, not bad usage
        return _report(args, f"failed: {error}", EXIT_FAILED)
    except DzsymError as error:
        return _report(args, f"error: {error}", EXIT_USAGE)
    except KeyboardInterrupt:
        return _interrupted(args)
    except BrokenPipeError as error:
        if not _stdout_closed():  # another pipe (a worker's, a solver's): a bug, not the reader's choice
            return _report(args, f"internal error: BrokenPipeError: {error} (rerun with --debug for the "
                           "traceback, and report it)", EXIT_INTERNAL)
        # The reader went away (| head): no result was delivered, so none is claimed; as a program that
        # SIGPIPE stopped, silently. stdout now goes nowhere, so the interpreter's last flush cannot fail.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return EXIT_STDOUT_CLOSED
    except Exception as error:  # the one boundary: a bug is one line, not a traceback, unless --debug
        if interrupts.is_interrupt(error, since=interrupts_before):  # a Ctrl-C that ctypes or a finally disguised
            return _interrupted(args)
        return _report(args, f"internal error: {type(error).__name__}: {error} (rerun with --debug for the "
                       "traceback, and report it)", EXIT_INTERNAL)


def _interrupted(args) -> int:
    return _report(args, "interrupted; " + getattr(args, "kept", "nothing was written"), EXIT_INTERRUPTED)


def _stdout_closed() -> bool:
    """Whether stdout is a pipe whose reader has gone (poll reports an error on its write end)."""
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poller.poll(0))
    except (OSError, ValueError, AttributeError):
        return False


def _report(args, message: str, code: int) -> int:
    if getattr(args, "debug", False):
        traceback.print_exc(file=sys.stderr)
    first = message.splitlines()[0] if message else message
    print(f"dzsym {args.command}: {first}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
