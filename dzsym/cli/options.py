"""Options several commands share: their checks (one line naming the option and value) and ``--preset``."""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from dataclasses import replace
from pathlib import Path

from dzsym.errors import ModelError
from dzsym.model.examples import MAX_STEPS

__all__ = ["MAX_SEED", "add_preset", "add_run_options", "count", "default_jobs", "jobs", "output_folder", "pairs",
           "positive", "run_options_text", "seed", "with_run_options", "writable"]

#: Why ``--timeout`` has a ceiling (:data:`dzsym.prove.check.MAX_QUERY_TIMEOUT`).
TIMEOUT_WHY = "z3 takes a query's timeout as a 32-bit count of milliseconds"
#: Seeds are stored as 64-bit signed integers (the sweep store's ``seed`` column): 0 <= seed < 2**63.
MAX_SEED = 2**63 - 1


def add_preset(parser) -> None:
    parser.add_argument("--preset", "--sets", dest="preset", default=None, metavar="NAME",
                        help="a preset of the law's defaults (jasim_t1/jasim_t2: 'paper' or 'consistent' "
                        "projection sets; wang2004/sato2005: 'case 1' or 'case 2' initial estimates); "
                        "default: the law's own")


def positive(option: str, value, *, most: float | None = None, why: str = "") -> float:
    """``value`` if it is a finite number > 0 (and <= ``most``), else a ModelError naming the option."""
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0):
        raise ModelError(f"{option} {value!r} must be a finite number > 0")
    if most is not None and value > most:
        raise ModelError(f"{option} {value!r} must be at most {most:g}{f' ({why})' if why else ''}")
    return value


def count(option: str, value, *, least: int = 1, most: int | None = None, why: str = "") -> int:
    """``value`` if it is an integer in ``[least, most]``, else a ModelError naming the option."""
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ModelError(f"{option} {value!r} must be >= {least}")
    if most is not None and value > most:
        raise ModelError(f"{option} {value!r} must be at most {most}{f' ({why})' if why else ''}")
    return value


def seed(option: str, value) -> int:
    """A seed: an integer in ``[0, 2**63)`` (it is stored as a 64-bit integer and replayed from the command line)."""
    return count(option, value, least=0, most=MAX_SEED, why="a seed is stored as a 64-bit integer")


def max_jobs() -> int:
    """The most processes ``--jobs`` may ask for: 4 per core (more only add memory: each holds sympy and z3)."""
    return 4 * default_jobs()


def jobs(option: str, value) -> int:
    """``--jobs N`` checked: 1 <= N <= :func:`max_jobs`."""
    return count(option, value, most=max_jobs(), why=f"4 per core of the {default_jobs()} this process may use")


def steps(option: str, t_final: float, dt: float) -> float:
    """``t_final`` if ``t_final / dt`` is a step count a run can take (:data:`~dzsym.model.examples.MAX_STEPS`)."""
    if t_final / dt > MAX_STEPS:
        raise ModelError(f"{option} {t_final!r} at dt {dt!r} is {t_final / dt:.3g} steps; at most {MAX_STEPS:.3g} "
                         "(2**53: beyond it a step's index is not exact in double precision)")
    return t_final


def _probe(option: str, folder: Path, what: str) -> None:
    """Create and remove a file in ``folder``: the only test of writability that /proc, read-only mounts,
    ACLs and root all answer truthfully (``os.access`` does not)."""
    try:
        handle, name = tempfile.mkstemp(dir=folder, prefix=".dzsym-probe-")
    except OSError as error:
        raise ModelError(f"{option} {what} cannot be written: {error.strerror or error}") from None
    os.close(handle)
    with contextlib.suppress(OSError):
        os.unlink(name)


def writable(option: str, path) -> Path:
    """``path`` if a file can be written there (its folder exists and a file can be created in it), else a
    ModelError naming the option; checked before the work, so that the work is never lost to the path."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ModelError(f"{option} {str(path)!r} is a folder, not a file")
    if not folder.is_dir():
        what = "is a file" if folder.exists() else "does not exist"
        raise ModelError(f"{option} {str(path)!r}: the folder {str(folder)!r} {what}")
    if path.exists() and not os.access(path, os.W_OK):
        raise ModelError(f"{option} {str(path)!r} cannot be written (permission denied)")
    _probe(option, folder, repr(str(path)))
    return path


def output_folder(option: str, path) -> Path:
    """``path`` as a folder files can be written into: created if missing (with its parents), refused in one
    line when it is a file, lies under a file, or cannot be written (/proc, read-only)."""
    path = Path(path)
    for above in (path, *path.parents):
        if above.exists() and not above.is_dir():
            where = "is a file" if above == path else f"lies under {str(above)!r}, a file"
            raise ModelError(f"{option} {str(path)!r} {where}, not a folder")
        if above.exists():
            break
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ModelError(f"{option} {str(path)!r} cannot be created: {error.strerror or error}") from None
    _probe(option, path, repr(str(path)))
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
                            help="the step of every RK4 run (default: the law's Horizons dt; the adaptive integrator "
                            "picks its own steps)")


def with_run_options(case, args, *, among=None):
    """``case`` with its horizons' step and limits as ``--dt`` and ``--limit`` say (the others as declared).

    Every bound is a finite number > 0 and names a signal of the case's loop (a state or an output);
    ``--dt`` is a finite number > 0. Anything else is a ModelError naming the option and the value.
    ``among``: the cases of one command (``dzsym check`` of every law): a signal must be one of some
    case's, and each case takes the bounds of the signals it has.
    """
    limits = pairs(getattr(args, "limits", None) or [], "limit")
    step = getattr(args, "dt", None)
    if step is not None:
        positive("--dt", step)
    if not limits and step is None:
        return case
    for name, bound in limits.items():
        positive(f"--limit {name}={bound!r}:", bound)
    signals = _signals(case)
    among = None if among is not None and len(among) < 2 else among
    known = signals if among is None else list(dict.fromkeys(s for c in among if c.loop is not None
                                                             for s in _signals(c)))
    unknown = sorted(set(limits) - set(known))
    if unknown:
        whose = f"of {case.name!r}" if among is None else f"of any of {', '.join(repr(c.name) for c in among)}"
        raise ModelError(f"--limit {unknown[0]}={limits[unknown[0]]!r}: {unknown[0]!r} is not a signal {whose}; "
                         f"{'its' if among is None else 'their'} signals are {', '.join(known)}")
    limits = {name: bound for name, bound in limits.items() if name in signals}
    if case.horizons is None:
        raise ModelError(f"--limit/--dt: case {case.name!r} declares no horizons (Horizons(dt=..., t_final=..., "
                         "check=...)) to run with")
    merged = {**dict(case.horizons.limits), **limits}
    return replace(case, horizons=replace(case.horizons, dt=case.horizons.dt if step is None else float(step),
                                          limits=merged))


def _signals(case) -> list:
    loop = case.require_loop("run")
    return [str(s) for s in loop.states] + [str(name) for name in loop.outputs]


def run_options_text(args) -> str:
    """``--dt`` and ``--limit`` as given, for a replay command that must run the same way (``""`` if none)."""
    text = f" --dt {args.dt!r}" if getattr(args, "dt", None) is not None else ""
    return text + "".join(f" --limit {item}" for item in getattr(args, "limits", None) or [])
