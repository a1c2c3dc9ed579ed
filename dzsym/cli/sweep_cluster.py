"""``dzsym sweep``'s chunked run: where the draws run (this process, ``--workers``, ``--scheduler``), the
results store (``--store``, ``--resume``), the progress bar and the summary (text, or ``--json``).

:mod:`dzsym.cli.sweep` registers the command and hands its parsed arguments here.
"""

from __future__ import annotations

import json
import math
import shlex
import sys
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from dzsym.cli.options import MAX_SEED, count, jobs, output_folder, writable
from dzsym.errors import ModelError
from dzsym.status import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from dzsym.sweep.runner import DEFAULT_CHUNK, run_chunked_sweep

__all__ = ["add_options", "check_options", "peak_rss_mib", "resume_command", "run", "summary"]

EPILOG = """where the draws run:
  (neither)           in this process, no cluster (the default)
  --workers K         a local Dask cluster of K worker processes, 1 thread each, on 127.0.0.1
  --scheduler ADDR    an existing Dask cluster: dask scheduler, then dask worker ADDR on each machine

Draw i of seed S is the same draw wherever it runs and whatever --chunk is, so the three give the
same rows. --store PATH keeps one row per draw (Parquet, one file per chunk, written as chunks
finish); --resume completes a store of the same law, seed and horizon, running only the draws it
lacks. Interrupted (Ctrl-C), the finished chunks are in the store and the message says how to resume."""


def add_options(parser) -> None:
    """The options of the chunked run, added to ``dzsym sweep``'s parser."""
    parser.add_argument("--chunk", type=int, default=None, metavar="K",
                        help=f"draws per chunk, a task on Dask and a file of the store (default: up to {DEFAULT_CHUNK})")
    parser.add_argument("--workers", type=int, default=None, metavar="K",
                        help="run on a local Dask cluster of K worker processes (1 thread each, 127.0.0.1)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on an existing Dask cluster, e.g. tcp://127.0.0.1:8786")
    parser.add_argument("--store", default=None, metavar="PATH",
                        help="keep one row per draw in this folder (Parquet; read with pyarrow.dataset)")
    parser.add_argument("--resume", action="store_true",
                        help="complete the --store of an earlier, interrupted sweep (same law, seed, horizon)")


def check_options(args) -> None:
    """One line naming the option and its value for each bad combination, before any work."""
    if args.chunk is not None:
        count("--chunk", args.chunk, most=MAX_SEED, why="a draw's index is a 64-bit integer")
    if args.workers is not None:
        jobs("--workers", args.workers)
    if args.workers is not None and args.scheduler is not None:
        raise ModelError(f"--workers {args.workers} and --scheduler {args.scheduler!r} exclude each other: give one")
    if args.scheduler is not None and not args.scheduler.strip():
        raise ModelError(f"--scheduler {args.scheduler!r} must be an address such as tcp://127.0.0.1:8786")
    if args.resume and args.store is None:
        raise ModelError("--resume needs --store PATH: the store to complete")
    if args.store is not None:  # a store that cannot be written fails now, not after the first chunk
        store = Path(args.store)
        if store.exists() and not store.is_dir():
            raise ModelError(f"--store {args.store!r} is a file, not a store folder")
        if store.is_dir():
            output_folder("--store", store)
        else:
            writable("--store", store)


def peak_rss_mib() -> float | None:
    """This process's peak resident set (``VmHWM``), or ``None`` where there is no ``/proc``."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def resume_command(args) -> str:
    """The command that completes this sweep's store."""
    words = ["dzsym", "sweep", args.target, "--samples", str(args.samples), "--seed", str(args.seed)]
    if args.t_final is not None:
        words += ["--t-final", f"{args.t_final:g}"]
    if args.preset:
        words += ["--preset", args.preset]
    if args.workers is not None:
        words += ["--workers", str(args.workers)]
    if args.scheduler is not None:
        words += ["--scheduler", args.scheduler]
    if getattr(args, "dt", None) is not None:
        words += ["--dt", repr(args.dt)]
    for item in getattr(args, "limits", None) or []:
        words += ["--limit", item]
    words += ["--store", args.store, "--resume"]
    return " ".join(shlex.quote(w) for w in words)


def summary(outcome) -> dict:
    """The machine summary of a :class:`~dzsym.sweep.runner.SweepOutcome` (``--json``)."""

    def property_entry(name, margin, row):
        return {"holds": bool(outcome.violations.get(name, 0) == 0), "worst_margin": margin,
                "measured": row.get(f"measured_{name}"), "allowed": row.get(f"allowed_{name}"),
                "violations": outcome.violations.get(name, 0), "checked": outcome.checked.get(name, 0),
                "draw": int(row["draw"]), "parameters": outcome.draw_of(row).parameters,
                "initial_state": outcome.draw_of(row).initial_state, "replay": outcome.replay(row)}

    return {
        "name": outcome.case, "samples": outcome.samples, "done": outcome.done, "ran": outcome.ran,
        "skipped": outcome.skipped, "interrupted": outcome.interrupted, "seed": outcome.seed,
        "t_final": outcome.t_final, "dt": outcome.dt, "preset": outcome.preset, "chunk": outcome.chunk,
        "where": outcome.where, "store": outcome.store, "seconds": outcome.seconds,
        "startup_seconds": outcome.startup_seconds,
        "draws_per_second": outcome.rate, "peak_rss_mib": peak_rss_mib(),
        "blow_ups": outcome.blow_ups,
        "blow_up_draws": [{"draw": int(r["draw"]), "time": r.get("blowup_time"), "signal": r.get("blowup_signal"),
                           "error": r.get("error"), "replay": outcome.replay(r)} for r in outcome.blow_up_rows],
        "workers": outcome.workers,
        "compiled_workers": sorted(w for w, e in outcome.workers.items() if e["compiled"]),
        "worst": {name: property_entry(name, margin, row) for name, (margin, row) in outcome.worst.items()},
    }


class _Rate(TextColumn):
    def __init__(self):
        super().__init__("")

    def render(self, task):
        seconds = task.fields.get("seconds") or 0.0
        ran = task.fields.get("ran") or 0
        return f"{ran / seconds:.0f} draws/s" if seconds > 0 else "- draws/s"


def run(args, case) -> int:
    """Run the sweep the arguments describe on ``case``; print the summary; the exit code."""
    stream = sys.stderr if args.json else sys.stdout
    live = sys.stderr.isatty()
    bar = Progress(TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(), _Rate(),
                   TextColumn("{task.fields[worst]}"), TimeRemainingColumn(), console=Console(stderr=True),
                   disable=not live)
    step = {"next": 0}

    def progress(state):
        worst = f"worst margin {state.worst_margin:.3g}" if math.isfinite(state.worst_margin) else ""
        bar.update(task, completed=state.done, total=state.total, worst=worst, ran=state.ran, seconds=state.seconds)
        if not live and state.done >= step["next"]:
            step["next"] = state.done + max(1, state.total // 10)
            print(f"[sweep {state.done}/{state.total}] {state.rate:.0f} draws/s, {worst or 'no margin yet'}",
                  file=sys.stderr, flush=True)

    if args.store is not None:
        args.kept = f"the finished chunks are in {args.store}; complete it with: {resume_command(args)}"
    with bar:
        task = bar.add_task("sweep", total=args.samples, worst="", ran=0, seconds=0.0)
        outcome = run_chunked_sweep(case, samples=args.samples, seed=args.seed, target=args.target,
                                    t_final=args.t_final, preset=args.preset, chunk=args.chunk,
                                    workers=args.workers, scheduler=args.scheduler, store=args.store,
                                    resume=args.resume, progress=progress)
    data = summary(outcome)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        _print_text(outcome, data, stream)
    if outcome.interrupted:
        if args.store is not None:
            print(f"dzsym sweep: interrupted after {outcome.done} of {outcome.samples} draws; the finished chunks "
                  f"are in {args.store}; complete it with: {resume_command(args)}", file=sys.stderr)
        else:
            print(f"dzsym sweep: interrupted after {outcome.done} of {outcome.samples} draws; the worst cases above "
                  "are those of the finished draws (the same --seed replays them; --store PATH keeps every draw "
                  "and --resume completes it)", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if outcome.holds else EXIT_FAILED


def _print_text(outcome, data, stream) -> None:
    resumed = f", {outcome.skipped} already stored" if outcome.skipped else ""
    print(f"{outcome.case}: {outcome.done} of {outcome.samples} draws (seed {outcome.seed}{resumed}), t_final="
          f"{outcome.t_final:g} s, {outcome.blow_ups} blow-ups, {outcome.rate:.0f} draws/s in {outcome.where}; "
          "worst case of each property:", file=stream)
    for name, entry in data["worst"].items():
        verdict = "holds" if entry["holds"] else f"VIOLATED on {entry['violations']} of {entry['checked']} draws"
        print(f"  {name}: {verdict}, worst margin {entry['worst_margin']:.4g} (measured {entry['measured']:.4g} "
              f"vs allowed {entry['allowed']:.4g})\n      draw {entry['draw']}; replay: {entry['replay']}", file=stream)
    for entry in data["blow_up_draws"]:
        print(f"  draw {entry['draw']} blew up: {entry['error']}\n      replay: {entry['replay']}", file=stream)
    for worker, entry in data["workers"].items():
        how = "compiled C" if entry["compiled"] else f"in memory ({entry['note']})"
        print(f"  worker {worker}: {entry['draws']} draws in {entry['chunks']} chunks, {how}", file=stream)
    if outcome.store:
        print(f"store: {outcome.store} (read it with pyarrow.dataset.dataset; pictures: dzsym report --sweep "
              f"{shlex.quote(outcome.store)})", file=stream)
