"""Options several commands share: their checks (one line naming the option and value) and ``--preset``."""

from __future__ import annotations

import math
import os
from pathlib import Path

from dzsym.errors import ModelError

__all__ = ["add_preset", "pairs", "positive", "writable"]


def add_preset(parser) -> None:
    parser.add_argument("--preset", "--sets", dest="preset", default=None, metavar="NAME",
                        help="a preset of the law's defaults (jasim_t1/jasim_t2: 'paper' or 'consistent' "
                        "projection sets; wang2004/sato2005: 'case 1' or 'case 2' initial estimates); "
                        "default: the law's own")


def positive(option: str, value) -> float:
    """``value`` if it is a finite number > 0, else a ModelError naming the option."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ModelError(f"{option} {value!r} must be a finite number > 0")
    return value


def writable(option: str, path) -> Path:
    """``path`` if a file can be written there (its folder exists and is writable), else a ModelError."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ModelError(f"{option} {str(path)!r} is a folder, not a file")
    if not folder.is_dir():
        raise ModelError(f"{option} {str(path)!r}: the folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ModelError(f"{option} {str(path)!r} cannot be written (permission denied)")
    return path


def default_jobs() -> int:
    """The default of ``--jobs``: one process per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def ranges(items, case) -> dict:
    """``--vary NAME=LOW:HIGH`` options as ``{name: (low, high)}``, each a design value of the case's loop."""
    out = {}
    names = {str(p) for p in case.require_loop("swept").parameters}
    for item in items:
        key, sep, value = item.partition("=")
        low, colon, high = value.partition(":")
        if not sep or not colon:
            raise ModelError(f"--vary {item!r} must be NAME=LOW:HIGH (e.g. epsilon=0.01:0.1)")
        if key.strip() not in names:
            raise ModelError(f"--vary {item!r}: {key.strip()!r} is not a parameter of {case.name!r}; "
                             f"its parameters are {', '.join(sorted(names))}")
        try:
            out[key.strip()] = (float(low), float(high))
        except ValueError:
            raise ModelError(f"--vary {item!r}: {low!r} and {high!r} must be numbers") from None
    return out


def pairs(items, what) -> dict:
    """``NAME=VALUE`` options as ``{name: float}``."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ModelError(f"--{what} {item!r} must be NAME=VALUE")
        try:
            number = float(value)
        except ValueError:
            raise ModelError(f"--{what} {item!r}: value {value!r} is not a number") from None
        if not math.isfinite(number):
            raise ModelError(f"--{what} {item!r}: value {value!r} must be a finite number")
        out[key.strip()] = number
    return out
