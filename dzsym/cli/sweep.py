"""``dzsym sweep``: draws of a law's dead zone and initial state (random or aimed), the worst case of each property."""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from dzsym.cli.options import (MAX_SEED, add_preset, add_run_options, positive, ranges, run_options_text, seed,
                               steps, with_run_options)
from dzsym.cli.options import count as whole_number
from dzsym.cli.sweep_cluster import EPILOG, add_options, check_options
from dzsym.cli.sweep_cluster import run as run_chunked
from dzsym.errors import DerivationError, ModelError
from dzsym.load import load_case
from dzsym.status import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_UNKNOWN
from dzsym.sweep.local import run_sweep
from dzsym.sweep.sampled import monitor_sweep, sweep_sampled
from dzsym.sweep.search import SEARCHES
from dzsym.testing.properties import HOLDS, INCONCLUSIVE

__all__ = ["register", "run"]


def register(commands) -> None:
    parser = commands.add_parser(
        "sweep", help="dead zones inside the law's bounds, random or aimed: worst case of each claimed property",
        description="Run N draws of a law (b_r, b_l, m inside its known dead-zone bounds, initial states in\n"
        "its box, estimates in their sets), random or aimed at the smallest margin (--search targeted),\n"
        "and report the worst case of each claimed property, rechecked with the finer run with its margin and\n"
        "numerical-error estimate, with the command that replays it.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym sweep jasim_t1 --samples 20\n  dzsym sweep wang2004 --samples 5 --t-final 1 --seed 3\n"
        "  dzsym sweep sato2005 --samples 30 --search targeted\n  dzsym sweep my_law.py --samples 50\n"
        "  dzsym sweep wang2004 --samples 2000 --t-final 0.5 --workers 2 --store w.sweep\n"
        "  dzsym sweep wang2004 --samples 2000 --t-final 0.5 --workers 2 --store w.sweep --resume\n"
        "  dzsym sweep my_law.py --samples 10 --sample-period 0.01 --delay\n"
        "  dzsym sweep my_law.py --samples 10 --sample-period 1e-4 --precision single\n"
        "  dzsym sweep my_law.py --samples 10 --sample-period 0.01 --monitor\n\n"
        + EPILOG + "\n\n"
        "exit codes: 0 every property held on every draw, 1 a draw violated one or blew up, 2 a failure\n"
        "within the numerical error (inconclusive) and nothing violated, 64 bad input, 130 interrupted\n"
        "(what finished is reported; with --store, the finished chunks are in the store).",
    )
    parser.add_argument("target", metavar="NAME|FILE")
    parser.add_argument("--samples", type=int, default=10, help="number of draws (simulations of the search)")
    parser.add_argument("--t-final", type=float, default=None, help="simulated seconds per draw")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random draws (reproducible)")
    parser.add_argument("--search", choices=SEARCHES, default="random",
                        help="random: uniform draws; targeted: Nelder-Mead on the smallest margin, from the "
                        "dead-zone corners and random draws")
    add_preset(parser)
    add_run_options(parser)
    parser.add_argument("--vary", action="append", default=[], metavar="NAME=LOW:HIGH",
                        help="draw this design value too, in [LOW, HIGH] (repeatable; added to the law's own "
                        "design_ranges); both ends must keep the claims' hypotheses")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout (the rest on stderr)")
    parser.add_argument("--sample-period", type=float, default=None, metavar="T",
                        help="run each draw with the controller sampled every T seconds and its command held, as "
                        "`dzsym simulate --sample-period` does (random draws, in this process; horizon: the law's "
                        "check horizon unless --t-final)")
    parser.add_argument("--delay", action="store_true", help="with --sample-period: apply each command one sample late")
    parser.add_argument("--precision", choices=("double", "single"), default=None,
                        help="with --sample-period: single runs each draw's controller in float32 C (the plant in "
                        "double) and reports the largest command error against float64 over the draws")
    parser.add_argument("--monitor", action="store_true",
                        help="with --sample-period: run the law's runtime monitor on each draw (its false alarms: "
                        "alarms on draws that keep every property) and on three runs the declaration excludes "
                        "(a dead-zone slope below its bounds, break points beyond them, an input disturbance of "
                        "3 rho); docs/DEPLOY.md")
    add_options(parser)
    parser.set_defaults(handler=run)


def _json_number(x):
    return x if isinstance(x, float) and math.isfinite(x) else (None if isinstance(x, float) else x)


def run(args) -> int:
    whole_number("--samples", args.samples, most=MAX_SEED, why="a draw's index is stored as a 64-bit integer")
    seed("--seed", args.seed)
    if args.t_final is not None:
        positive("--t-final", args.t_final)
    check_options(args)
    chunked = any(v is not None for v in (args.chunk, args.workers, args.scheduler, args.store)) or args.resume
    if chunked and args.search != "random":
        raise ModelError(f"--search {args.search} runs in this process: it cannot be combined with --chunk, "
                         "--workers, --scheduler, --store or --resume")
    case = with_run_options(load_case(args.target), args)
    if args.t_final is not None and case.horizons is not None:
        steps("--t-final", args.t_final, case.horizons.dt)
    if args.vary:
        try:
            case = replace(case, design_ranges={**case.design_ranges, **ranges(args.vary, case)})
        except DerivationError as error:
            raise ModelError(f"--vary: {error}") from None
    if args.sample_period is not None or args.delay or args.precision is not None or args.monitor:
        if (args.delay or args.precision is not None or args.monitor) and args.sample_period is None:
            needs = "--delay" if args.delay else "--precision" if args.precision is not None else "--monitor"
            raise ModelError(f"{needs} needs --sample-period T")
        if args.monitor and (args.delay or args.precision is not None):
            raise ModelError("--monitor watches the float64 controller with a zero-order hold: drop "
                             f"{'--delay' if args.delay else '--precision'}")
        if chunked or args.search != "random":
            raise ModelError("--sample-period runs random draws in this process: it cannot be combined with "
                             "--search targeted, --chunk, --workers, --scheduler, --store or --resume")
        return _run_sampled(args, case)
    if chunked:  # chunks of draws, here or on Dask, kept in a store
        return run_chunked(args, case)
    stream = sys.stderr if args.json else sys.stdout
    live = sys.stderr.isatty()
    bar = Progress(TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                   TextColumn("{task.fields[worst]}"), console=Console(stderr=True), disable=not live)
    worst, count = {"margin": math.inf}, {"done": 0}

    def progress(index, draw, outcome):
        count["done"] += 1
        if isinstance(outcome, Exception):
            print(f"  draw {index}: {outcome}", file=stream)
        else:
            worst["margin"] = min([worst["margin"], *(r.margin for r in outcome.values())])
        bar.update(task, completed=count["done"], worst=f"smallest margin {worst['margin']:.3g}")
        if not live and count["done"] % max(1, args.samples // 10) == 0:
            print(f"[sweep {count['done']}/{args.samples}] smallest margin so far {worst['margin']:.3g}",
                  file=sys.stderr, flush=True)

    with bar:
        task = bar.add_task("sweep", total=args.samples, worst="")
        result = run_sweep(case, samples=args.samples, seed=args.seed, t_final=args.t_final, preset=args.preset,
                           search_method=args.search, progress=progress)
    again = (f"dzsym sweep {args.target} --samples {result.samples} --seed {result.seed} --search {result.search}"
             + (f" --t-final {args.t_final:g}" if args.t_final else "") + (f" --preset '{args.preset}'" if args.preset else "")
             + run_options_text(args))
    if args.json:
        print(json.dumps({
            "name": case.name, "samples": result.samples, "done": result.done, "interrupted": result.interrupted,
            "seed": result.seed, "search": result.search,
            "t_final": result.t_final, "dt": case.horizons.dt, "limits": dict(case.horizons.limits),
            "simulations": result.simulations, "outcome": result.outcome,
            "blow_ups": len(result.blow_ups), "sweep": again,
            "worst": {k: {**{f: _json_number(v) for f, v in w.result.as_dict().items()},
                          "draw": w.draw.index, "parameters": w.draw.parameters,
                          "initial_state": w.draw.initial_state,
                          "replay": w.draw.replay(args.target, result.t_final) + run_options_text(args)}
                      for k, w in result.worst.items()},
        }, indent=2))
    else:
        print(f"{case.name}: {result.done} of {result.samples} draws ({result.search} search, seed {result.seed}), "
              f"t_final={result.t_final:g} s, {result.simulations} simulations, {len(result.blow_ups)} blow-ups; "
              "worst case of each property (rechecked with the finer run):")
        for worst in result.worst.values():
            print(f"  {worst.result}\n      draw {worst.draw.index}; replay: "
                  f"{worst.draw.replay(args.target, result.t_final)}{run_options_text(args)}")
        for draw, error in result.blow_ups:
            print(f"  blow-up at draw {draw.index}: {error}\n      replay: {draw.replay(args.target, result.t_final)}")
        if result.outcome != HOLDS:
            print(f"  {result.outcome}: seed {result.seed}; rerun the sweep: {again}")
    if result.interrupted:
        print(f"dzsym sweep: interrupted after {result.done} of {result.samples} draws; the worst cases above "
              "are those of the finished draws (the same --seed replays them)", file=sys.stderr)
        return EXIT_INTERRUPTED
    if result.outcome == HOLDS:
        return EXIT_OK
    return EXIT_UNKNOWN if result.outcome == INCONCLUSIVE else EXIT_FAILED


def _run_sampled(args, case) -> int:
    """``--sample-period T [--delay]``: the sampled loop on each random draw (:func:`dzsym.sweep.sampled.sweep_sampled`)."""
    period = positive("--sample-period", args.sample_period)
    horizons = case.horizons
    t_final = args.t_final if args.t_final is not None else (horizons.check or horizons.t_final)
    if abs(round(t_final / period) * period - t_final) > 1e-9 * max(1.0, t_final) or round(t_final / period) < 1:
        raise ModelError(f"--t-final {t_final!r} must be a whole number of sample periods {period!r}")
    stream = sys.stderr if args.json else sys.stdout
    if args.monitor:
        return _run_monitor(args, case, period, t_final)

    def progress(index, draw, outcome):
        if isinstance(outcome, Exception):
            print(f"  draw {index}: {outcome}", file=stream)

    result = sweep_sampled(case, samples=args.samples, seed=args.seed, period=period, delay=args.delay,
                           precision=args.precision or "double", t_final=t_final, preset=args.preset,
                           progress=progress)
    extra = result.replay_options() + run_options_text(args)
    if args.json:
        print(json.dumps({
            "name": case.name, "samples": result.samples, "seed": result.seed, "t_final": result.t_final,
            "period": result.period, "delay": result.delay, "outcome": result.outcome,
            "blow_ups": len(result.blow_ups), "not_read": list(result.skipped), "precision": result.precision,
            **({"command": {**result.command[0].as_dict(), "draw": result.command[1].index}}
               if result.command is not None else {}),
            "worst": {k: {**{f: _json_number(v) for f, v in w.result.as_dict().items()}, "draw": w.draw.index,
                          "parameters": w.draw.parameters, "initial_state": w.draw.initial_state,
                          "replay": w.draw.replay(args.target, result.t_final) + extra}
                      for k, w in result.worst.items()},
        }, indent=2))
    else:
        hold = "zero-order hold" + (", one sample of delay" if args.delay else "")
        where = ", controller in float32 C" if result.precision == "single" else ""
        print(f"{case.name}: {result.samples} draws (random, seed {result.seed}), t_final={result.t_final:g} s, "
              f"sampled at T={period:g} s ({hold}{where}), {len(result.blow_ups)} blow-ups; worst case of each "
              "property:")
        if result.command is not None:
            difference, draw = result.command
            print(f"  worst float32 {difference}\n      draw {draw.index}; replay: "
                  f"{draw.replay(args.target, result.t_final)}{extra}")
        for worst in result.worst.values():
            print(f"  {worst.result}\n      draw {worst.draw.index}; replay: "
                  f"{worst.draw.replay(args.target, result.t_final)}{extra}")
        for draw, error in result.blow_ups:
            print(f"  blow-up at draw {draw.index}: {error}\n      replay: {draw.replay(args.target, result.t_final)}"
                  f"{extra}")
        if result.skipped:
            print(f"  not read on a sampled run: {', '.join(result.skipped)} (the continuous law's pointwise rate)")
    if result.outcome == HOLDS:
        return EXIT_OK
    return EXIT_UNKNOWN if result.outcome == INCONCLUSIVE else EXIT_FAILED


def _run_monitor(args, case, period, t_final) -> int:
    """``--sample-period T --monitor``: :func:`dzsym.sweep.sampled.monitor_sweep`; exit 1 on a false alarm."""
    found = monitor_sweep(case, samples=args.samples, seed=args.seed, period=period, t_final=t_final)
    if args.json:
        print(json.dumps({"name": case.name, **found.as_dict()}, indent=2, default=_json_number))
    else:
        print(f"{case.name}: runtime monitor ({len(found.conditions)} conditions: {', '.join(found.conditions)}), "
              f"t_final={t_final:g} s, sampled at T={period:g} s: {found}")
        for index in found.false_alarms:
            print(f"  false alarm on draw {index} (every sampled property holds there)")
        for label, (run, broken) in found.out_of_model.items():
            if run is None:
                print(f"  out of the model, {label}: the run blew up ({broken[0]})")
                continue
            print(f"  out of the model, {label}: {run}; sampled properties broken: "
                  f"{', '.join(broken) if broken else 'none'}")
    if found.false_alarms:
        return EXIT_FAILED
    return EXIT_OK if found.outcome == HOLDS else (EXIT_UNKNOWN if found.outcome == INCONCLUSIVE else EXIT_FAILED)
