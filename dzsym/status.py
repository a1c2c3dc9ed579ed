"""One status vocabulary and one exit-code table, used by every command.

Every verdict, property, section and row has a status: ``pass``, ``FAIL``, ``unknown`` or
``skipped``. A combination is as bad as its worst part (``FAIL`` > ``unknown`` > ``pass``;
``skipped`` never makes a run fall short), and :data:`EXIT_CODES` maps it to the command's exit code.
"""

from __future__ import annotations

__all__ = ["PASS", "FAIL", "UNKNOWN", "SKIPPED", "STATUSES", "EXIT_CODES", "EXIT_OK", "EXIT_FAILED",
           "EXIT_UNKNOWN", "EXIT_USAGE", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_STDOUT_CLOSED", "combine_status", "exit_code"]

PASS, FAIL, UNKNOWN, SKIPPED = "pass", "FAIL", "unknown", "skipped"
#: Worst first.
STATUSES = (FAIL, UNKNOWN, PASS, SKIPPED)

EXIT_OK, EXIT_FAILED, EXIT_UNKNOWN, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 64, 70, 130
#: stdout was closed before the output was written: 128 + SIGPIPE, the code of a program SIGPIPE stops.
EXIT_STDOUT_CLOSED = 141

#: The exit code of each status, and of the outcomes that are not a status.
EXIT_CODES = {
    PASS: EXIT_OK,
    SKIPPED: EXIT_OK,
    FAIL: EXIT_FAILED,
    UNKNOWN: EXIT_UNKNOWN,
    "bad input": EXIT_USAGE,
    "internal error": EXIT_INTERNAL,
    "interrupted": EXIT_INTERRUPTED,
    "stdout closed": EXIT_STDOUT_CLOSED,
}


def combine_status(statuses) -> str:
    """The worst of ``statuses`` (``FAIL`` > ``unknown`` > ``pass``); ``skipped`` when all are skipped.

    Examples
    --------
    >>> combine_status(["pass", "unknown", "skipped"])
    'unknown'
    >>> combine_status([])
    'skipped'
    """
    statuses = list(statuses)
    for status in STATUSES:
        if status in statuses:
            if status == SKIPPED and any(s != SKIPPED for s in statuses):
                continue
            return status
    return SKIPPED


def exit_code(status: str) -> int:
    """The exit code of ``status`` (:data:`EXIT_CODES`)."""
    return EXIT_CODES[status]
