"""Options several commands share: their checks (one line naming the option and value) and ``--preset``."""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path

from dzsym.errors import ModelError

__all__ = ["add_preset", "add_run_options", "pairs", "positive", "run_options_text", "with_run_options",
           "writable"]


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


def add_run_options(parser, *, dt: bool = True) -> None:
    """``--limit NAME=VALUE`` (repeatable) and, unless the command has its own, ``--dt``: how the command's
    runs are made, over the law's ``Horizons`` (:func:`with_run_options`)."""
    parser.add_argument("--limit", action="append", default=[], metavar="NAME=VALUE", dest="limits",
                        help="the bound past which a signal counts as blown up (repeatable), e.g. --limit v=1e7; "
                        "default: the law's Horizons(limits=...), else 1e6")
    if dt:
        parser.add_argument("--dt", type=float, default=None,
                            help="the RK4 step of every run (default: the law's Horizons dt)")


def with_run_options(case, args):
    """``case`` with its horizons' step and limits as ``--dt`` and ``--limit`` say (the others as declared).

    Every bound is a finite number > 0 and names a signal of the case's loop (a state or an output);
    ``--dt`` is a finite number > 0. Anything else is a ModelError naming the option and the value.
    """
    limits = pairs(getattr(args, "limits", None) or [], "limit")
    step = getattr(args, "dt", None)
    if step is not None:
        positive("--dt", step)
    if not limits and step is None:
        return case
    for name, bound in limits.items():
        positive(f"--limit {name}={bound!r}:", bound)
    loop = case.require_loop("run")
    signals = [str(s) for s in loop.states] + [str(name) for name in loop.outputs]
    unknown = sorted(set(limits) - set(signals))
    if unknown:
        raise ModelError(f"--limit {unknown[0]}={limits[unknown[0]]!r}: {unknown[0]!r} is not a signal of "
                         f"{case.name!r}; its signals are {', '.join(signals)}")
    if case.horizons is None:
        raise ModelError(f"--limit/--dt: case {case.name!r} declares no horizons (Horizons(dt=..., t_final=..., "
                         "check=...)) to run with")
    merged = {**dict(case.horizons.limits), **limits}
    return replace(case, horizons=replace(case.horizons, dt=case.horizons.dt if step is None else float(step),
                                          limits=merged))


def run_options_text(args) -> str:
    """``--dt`` and ``--limit`` as given, for a replay command that must run the same way (``""`` if none)."""
    text = f" --dt {args.dt!r}" if getattr(args, "dt", None) is not None else ""
    return text + "".join(f" --limit {item}" for item in getattr(args, "limits", None) or [])
