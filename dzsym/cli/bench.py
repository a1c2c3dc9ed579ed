"""``dzsym bench``: generated code and batch sweeps against the usual Python way and hand-written C."""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from dataclasses import replace

from dzsym.benchmarks.commands import COMMANDS, QUICK_COMMANDS, per_draw_ratio, run_commands
from dzsym.benchmarks.peers import PEERS
from dzsym.benchmarks.reference import reference_source
from dzsym.benchmarks.runner import FULL, QUICK, machine_info, run_benchmarks
from dzsym.benchmarks.sweep_scaling import FULL_SCALING, QUICK_SCALING, format_scaling, sweep_scaling
from dzsym.load import load_cases
from dzsym.status import EXIT_OK

__all__ = ["format_commands", "format_report", "register"]


def register(commands) -> None:
    parser = commands.add_parser(
        "bench",
        help="time the generated closed loops against lambdify + solve_ivp and hand-written C",
        description="Time, in one run and interleaved, each law with a benchmark (by default law S on paper "
        "001's plant and theorem 2 on the LuGre link; a law file that declares Case(benchmark=...)): sympy.lambdify + scipy solve_ivp, dzsym's generated C (trajectory via casadi.external, "
        "final state only / decimated / full trajectory), dzsym.simulate, a hand-written C RK4, dzsym's compiled "
        "adaptive integrator with switching events, CasADi's CVODES over its virtual machine, solve_ivp over the "
        "compiled rhs (each adaptive one at the loosest tolerance as accurate as solve_ivp), and a batch "
        "of dead-zone draws through Function.map with threads against serial; then the peak memory of a "
        "streamed 10,000-draw sweep of the first law and the prover's time per claim. Prints medians, ratios and "
        "whether the variants' final states agree (a comparison that does not agree is marked void).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym bench --quick\n  dzsym bench --json > bench.json\n"
        "  dzsym bench --quick --no-prove sato2005\n\n"
        "exit codes: 0 measured (a MISSED target is reported, not an error: timings depend on the\n"
        "machine and its load), 64 bad input (a law without a benchmark).",
    )
    parser.add_argument("targets", nargs="*", metavar="NAME|FILE",
                        help="laws to benchmark (default: every bundled law that declares a benchmark)")
    parser.add_argument("--quick", action="store_true",
                        help="10 s horizons and fewer repetitions (under three minutes on 2 cores)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON on stdout")
    parser.add_argument("--no-prove", action="store_true", help="skip timing the prover's bundled claims")
    parser.add_argument("--sweep-scaling", action="store_true",
                        help="instead: sweep draws/s in this process and on 1 and 2 local Dask workers, Dask's "
                        "overhead per task, and the peak memory of a 100,000-draw sweep with --store (first law)")
    parser.add_argument("--commands", action="store_true",
                        help="instead: the commands users run (simulate, sweep, check, mutate, verify), each a fresh "
                        "process, wall time and peak memory against their targets, and a sweep's cost per draw "
                        "against one run of the integrator (with --quick: simulate, sweep and verify only)")
    parser.set_defaults(handler=run)


def run(args) -> int:
    if args.sweep_scaling:
        return _sweep_scaling(args)
    if args.commands:
        return _commands(args)
    config = QUICK if args.quick else FULL
    if args.no_prove:
        config = replace(config, prove=False)
    if args.targets:
        cases = [case for target in args.targets for case in load_cases(target)]
        for case in cases:
            reference_source(case)  # a clear error now for a law without a benchmark, not after the others
        provers = cases
    else:
        provers = load_cases(None)
        cases = [case for case in provers if case.benchmark is not None]
    words = ["dzsym bench"] + [flag for flag, on in (("--quick", args.quick), ("--json", args.json),
                                                    ("--no-prove", args.no_prove)) if on]
    words += list(args.targets)

    def progress(message):
        print(message, file=sys.stderr, flush=True)

    results = run_benchmarks(cases, config, provers=provers, progress=progress, command=" ".join(words))
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        print(format_report(results))
    return EXIT_OK


def _sweep_scaling(args) -> int:
    target = args.targets[0] if args.targets else next(c.name for c in load_cases(None) if c.benchmark is not None)
    case = load_cases(target)[0]
    results = sweep_scaling(case, target, QUICK_SCALING if args.quick else FULL_SCALING,
                            progress=lambda message: print(message, file=sys.stderr, flush=True))
    print(json.dumps(results, indent=2) if args.json else format_scaling(results))
    return EXIT_OK


def _commands(args) -> int:
    def progress(message):
        print(message, file=sys.stderr, flush=True)

    target = args.targets[0] if args.targets else "sato2005"
    with tempfile.TemporaryDirectory(prefix="dzsym-bench-") as directory:
        rows = run_commands(QUICK_COMMANDS if args.quick else COMMANDS, directory=directory, progress=progress)
    progress(f"[commands] {target}: a sweep's seconds per draw against one watched adaptive run")
    draw = per_draw_ratio(load_cases(target)[0])
    results = {"benchmark": "dzsym bench --commands", "machine": machine_info(), "commands": rows, "per_draw": draw}
    if hasattr(os, "getloadavg"):
        results["machine"]["load_average_at_end"] = list(os.getloadavg())
    print(json.dumps(results, indent=2) if args.json else format_commands(results))
    return EXIT_OK


def format_commands(results: dict) -> str:
    """The table of ``dzsym bench --commands``: per command its wall and CPU seconds, peak memory and target."""
    machine = results["machine"]
    lines = [f"dzsym bench --commands ({machine['cpu_count']} cores; load average at start "
             f"{', '.join(f'{x:.1f}' for x in machine.get('load_average_at_start') or [])}, at end "
             f"{', '.join(f'{x:.1f}' for x in machine.get('load_average_at_end') or [])})", "",
             f"  {'command':<44}{'wall s':>8}{'cpu s':>8}{'peak MiB':>10}{'target':>16}{'ratio':>7}  met"]
    for row in results["commands"]:
        goal = f"{row['target_seconds']:g} s" + (f", {row['target_peak_mib']:g} MiB" if row["target_peak_mib"] else "")
        met = "met" if row["met"] else ("MISSED" if row["ran"] else f"FAILED (exit {row['exit_code']})")
        lines.append(f"  {row['label']:<44}{row['wall_seconds']:>8.2f}{row['cpu_seconds']:>8.2f}"
                     f"{row['peak_rss_mib']:>10.0f}{goal:>16}{row['ratio']:>7.2f}  {met}")
    draw = results["per_draw"]
    lines.append("")
    lines.append(f"  sweep of {draw['law']} over {draw['t_final']:g} s: {1e3 * draw['seconds_per_draw']:.2f} ms per draw, "
                 f"one watched adaptive run {1e3 * draw['seconds_per_run']:.2f} ms: ratio {draw['ratio']:.2f} "
                 f"(target <= {draw['target']:g}: {'met' if draw['met'] else 'MISSED'})")
    lines.append("  ratios are wall time over the target; wall time on a loaded machine reads beside cpu s")
    return "\n".join(lines)


def _number(value, digits=3, suffix="", *, void=True):
    if value is None:
        return "void" if void else "-"
    if value == 0:
        return f"0{suffix}"
    return f"{value:.{digits}g}{suffix}"


def format_report(results: dict) -> str:
    """The human-readable tables of :func:`~dzsym.benchmarks.runner.run_benchmarks`' results."""
    machine = results["machine"]
    header = (f"{results['command']}  ({results['date']}; {machine['cpu_count']} cores, CasADi {machine['casadi']}, "
              f"{machine['compiler']}, flags {' '.join(machine['compiler_flags'])})")
    lines = [header, ""]
    for problem in results["problems"]:
        lines.append(f"{problem['name']}: {problem['title']}, {problem['t_final']:g} s, RK4 dt = {problem['dt']:g} "
                     f"({problem['n_steps']} steps, {problem['n_states']} states); medians")
        lines.append(f"  {'variant':<28}{'ns/step':>10}{'s/run':>11}{'x C':>8}{'x ivp':>9}{'err vs ref':>12}  agrees")
        for label, entry in problem["variants"].items():
            agreement = entry["agreement"]
            agrees = ("yes" if agreement["agrees"] else "NO (void)") + f" {agreement['difference']:.1e} " \
                f"<= {agreement['tolerance']:.0e} vs {agreement['against']}"
            lines.append(f"  {label:<28}{_number(entry.get('ns_per_step'), 4, void=entry['void']):>10}"
                         f"{_number(entry['seconds_per_run'], 3):>11}{_number(entry['ratio_to_c'], 3):>8}"
                         f"{_number(entry.get('speedup_vs_solve_ivp'), 3, void=entry['void']):>9}"
                         f"{entry['error_vs_reference']:>12.1e}  {agrees}")
        ivp = problem["variants"]["lambdify_solve_ivp"]
        lines.append(f"  lambdify_solve_ivp: {ivp['rhs_calls']} RHS calls, {ivp['us_per_rhs_call']:.1f} us per call")
        matched = problem["variants"].get("dzsym_compiled_matched")
        if matched:
            lines.append(f"  dzsym_compiled_matched runs at dt = {matched['dt']:g}")
        compiled_ivp = problem["variants"].get("solve_ivp_compiled_rhs")
        if compiled_ivp:
            lines.append(f"  solve_ivp_compiled_rhs: {compiled_ivp['rhs_calls']} RHS calls, "
                         f"{compiled_ivp['us_per_rhs_call']:.1f} us per call")
        for label in ("dzsym_adaptive", "dzsym_adaptive_no_events", "casadi_cvodes_vm"):
            entry = problem["variants"].get(label)
            if entry:
                stats = entry.get("integrator") or {}
                counts = (f"; {stats['accepted_steps']} steps, {stats['rejected_steps']} rejected, "
                          f"{stats['rhs_calls']} RHS calls, {stats['events_located']} events located, "
                          f"{stats['sliding_phases']} sliding phases") if stats else ""
                lines.append(f"  {label} at rtol = {entry['rtol']:g}, atol = {entry['atol']:g}{counts}")
        for peer in PEERS:
            entry = problem["variants"].get(peer.label)
            if entry:
                stats = entry.get("integrator") or {}
                counts = (f"; {stats['accepted_steps']} steps, {stats['rejected_steps']} rejected"
                          if "accepted_steps" in stats else "")
                lines.append(f"  {peer.label} at rtol = {entry['rtol']:g}, atol = {entry['atol']:g}{counts}; switches: "
                             f"{entry['switches']}")
        for label, reason in (problem.get("peers_skipped") or {}).items():
            lines.append(f"  {label}: skipped, {reason} (pip install 'dzsym[peers]')")
        for label, ladder in (problem.get("ladders") or {}).items():
            if label not in problem["variants"]:
                tried = ", ".join(f"{row['rtol']:g}: {row['error_vs_reference']:.1e}" for row in ladder)
                lines.append(f"  {label}: no rtol as accurate as solve_ivp (rtol: error {tried})")
        cost = problem["output_cost"]
        keys = [k for k in cost if k.startswith("decimation_")]
        lines.append(f"  output cost (generated, / final state only): {keys[0]} {cost[keys[0]]:.3f}, "
                     f"full {cost['full']:.3f}; hand-written C: {cost['c_reference'][keys[0]]:.3f}, "
                     f"{cost['c_reference']['full']:.3f}")
        study = problem.get("events_study")
        if study:
            lines.append(f"  error vs cost (final state against {study['reference']['method']}; that reference is "
                         f"{study['reference']['difference_from_fine_c_rk4']:.1e} from the C RK4 at dt/"
                         f"{results['config']['reference_refinement']}):")
            lines.append(f"    {'rtol':>7}{'events s':>11}{'error':>9}{'steps':>8}{'no events s':>13}{'error':>9}"
                         f"{'steps':>9}{'RK4 same cost dt':>18}{'error':>9}")
            for row in study["rows"]:
                e, b, r = row["events"], row["no_events"], row["rk4_same_cost"]
                lines.append(f"    {row['rtol']:>7.0e}{e['seconds']:>11.2e}{e['error']:>9.1e}{e['accepted_steps']:>8}"
                             f"{b['seconds']:>13.2e}{b['error']:>9.1e}{b['accepted_steps']:>9}{r['dt']:>18.2e}"
                             f"{r['error']:>9.1e}")
        batch = problem["batch"]
        s = batch["seconds"]
        load = batch["other_processes_cores"]
        lines.append(f"  batch, {batch['draws']} draws x {batch['n_steps']} steps: threads({batch['threads']}) "
                     f"{s['batch_threads']:.3f} s, serial {s['batch_serial']:.3f} s, hand-written C loop "
                     f"{s['c_reference_loop']:.3f} s; thread speedup {_number(batch['thread_speedup'])}, "
                     f"serial / C {_number(batch['serial_ratio_to_c'])}; "
                     f"other processes {_number(load, 2)} cores; agrees: {not batch['void']}")
        lines.append("")
    sweep = results.get("sweep") or {}
    if "error" in sweep:
        lines.append(f"sweep: failed: {sweep['error']}")
    elif sweep:
        lines.append(f"sweep: {sweep['draws']} draws x {sweep['n_steps']} steps ({sweep.get('law', '')}, chunks of {sweep['chunk']}, "
                     f"{sweep['threads']} threads), {sweep['seconds']:.2f} s, peak RSS {sweep['peak_rss_mib']:.0f} MiB, "
                     f"tracemalloc peak {sweep['tracemalloc_peak_mib']:.1f} MiB")
    if results.get("provers"):
        total = sum(v["seconds"] for v in results["provers"])
        lines.append(f"provers: {len(results['provers'])} bundled claims, {total:.1f} s")
        for v in results["provers"]:
            lines.append(f"  {v['derivation'] + ' ' + v['claim_id']:<34}{v['seconds']:>8.2f} s  {v['verdict']:<9}"
                         f"{v['method']}")
    lines.append("")
    lines.append("targets:")
    for row in results["targets"]:
        met = {True: "met", False: "MISSED", None: "void"}[row["met"]]
        note = f"  ({row['note']})" if row.get("note") else ""
        lines.append(f"  [{met:>6}] {row['problem']}: {row['target']}: {_number(row['measured'])}{note}")
    lines.append(f"\ntotal {results['seconds']:.0f} s")
    return "\n".join(lines)
