"""``dzsym simulate``: run one law's closed loop with changed parameters and check its claimed properties."""

from __future__ import annotations

import argparse
import json
import sys

from dzsym.cli.options import add_preset, add_run_options, pairs, positive, steps, with_run_options, writable
from dzsym.errors import ModelError
from dzsym.load import load_case
from dzsym.simulate.integrate import DEFAULT_LIMIT, MEMORY_LIMIT, RTOL_RANGE
from dzsym.simulate.plots import plot_path, save_plot
from dzsym.simulate.sampled import PRECISIONS as SAMPLED_PRECISIONS
from dzsym.status import EXIT_FAILED, EXIT_OK, EXIT_UNKNOWN
from dzsym.testing.properties import (
    CHECK_ATOL,
    CHECK_METHODS,
    CHECK_RTOL,
    CHECK_SAMPLES,
    CHECKS,
    HOLDS,
    INCONCLUSIVE,
    TOLERANCE_RATIO,
    check_draw,
)
from dzsym.testing.sampled import check_sampled, largest_period

__all__ = ["SAMPLES", "register", "run"]

#: Samples the adaptive method keeps by default: enough for a plot, independent of the horizon, and the
#: same as every check's (CHECK_SAMPLES), so a sweep's replay command reads the same samples.
SAMPLES = CHECK_SAMPLES


def register(commands) -> None:
    parser = commands.add_parser(
        "simulate", help="simulate a law's closed loop and check its claimed properties",
        description="Simulate one law's closed loop (a bundled NAME or a law FILE) with changed parameters,\n"
        "print the envelopes and the claimed properties (run twice: by default with the compiled adaptive\n"
        "integrator at --rtol/--atol and at both 10x smaller, every property read at each accepted step;\n"
        "with --method rk4 at dt and dt/2; each with its margin and numerical-error estimate) and the time\n"
        "to enter 2x Omega_eps, optionally plot or print JSON.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym simulate sato2005 --set b_r=0.6 --set b_l=-0.7 --t-final 5\n"
        "  dzsym simulate wang2004 --set epsilon=0.01 --plot w.png\n"
        "  dzsym simulate jasim_t1 --preset paper --json\n"
        "  dzsym simulate jasim_t1 --preset paper --set Phi_max=0.3 --init Phihat=0.2 --property dissipation_windows\n"
        "  dzsym simulate my_law.py --plot my_law.png\n"
        "  dzsym simulate jasim_t2 --t-final 200 --rtol 1e-9 --atol 1e-11\n"
        "  dzsym simulate jasim_t2 --method rk4 --dt 1e-4 --t-final 5\n"
        "  dzsym simulate wang2004 --sample-period 1e-3 --delay\n"
        "  dzsym simulate my_law.py --largest-period --delay\n"
        "  dzsym simulate my_law.py --precision single\n\n"
        "exit codes: 0 every claimed property holds, 1 a property is violated or the run blew up, 2 a property\n"
        "fails within the numerical error (inconclusive), 64 bad input.",
    )
    parser.add_argument("target", metavar="NAME|FILE")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter (repeatable), e.g. --set m_r=1.25")
    parser.add_argument("--init", action="append", default=[], metavar="STATE=VALUE",
                        help="override an initial state (repeatable), e.g. --init x_1=0")
    parser.add_argument("--t-final", type=float, default=None, help="simulated seconds (default: the law's)")
    parser.add_argument("--dt", type=float, default=None,
                        help="RK4 step (default: the law's), or the spacing of the samples kept by the adaptive "
                        "method (default: t_final / --samples)")
    parser.add_argument("--samples", type=int, default=SAMPLES,
                        help=f"samples kept by the adaptive method when --dt is not given ({SAMPLES}; the "
                        "properties are read at every accepted step whatever this is)")
    parser.add_argument("--method", choices=CHECK_METHODS, default="adaptive",
                        help="the compiled adaptive Dormand-Prince 5(4) with the law's switching surfaces located "
                        "as events (default), or fixed-step RK4")
    parser.add_argument("--rtol", type=float, default=CHECK_RTOL,
                        help=f"relative tolerance of the adaptive method ({CHECK_RTOL:g})")
    parser.add_argument("--atol", type=float, default=CHECK_ATOL,
                        help=f"absolute tolerance of the adaptive method ({CHECK_ATOL:g})")
    add_preset(parser)
    add_run_options(parser, dt=False)
    parser.add_argument("--property", action="append", default=[], metavar="NAME", dest="extra_properties",
                        help="check this property too (repeatable), e.g. dissipation_windows, the windowed form "
                        "V(t2) + int_t1^t2 k_d s_eps^2 <= V(t1) that no bundled law claims")
    parser.add_argument("--plot", metavar="FILE", help="save x_tilde_1, s, v and V to this file, in the format its "
                        "extension names (.png, .pdf, .svg, ...); an existing file is replaced whole, keeping its mode")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--in-memory", action="store_true",
                        help="do not compile to C (CasADi's virtual machine; the adaptive method needs C, so RK4)")
    parser.add_argument("--sample-period", type=float, default=None, metavar="T",
                        help="run the controller as a target does: sampled every T seconds, its command held (zero-order "
                        "hold), its observer and estimates advanced by forward Euler at T, the plant integrated between "
                        "samples (docs/DEPLOY.md); horizon: the law's check horizon unless --t-final")
    parser.add_argument("--delay", action="store_true",
                        help="with --sample-period: apply each command one sample late")
    parser.add_argument("--largest-period", action="store_true",
                        help="find, by bisection over sampled runs of this draw, the largest sample period at which "
                        "every property holds (with --delay: with a delay of one sample)")
    parser.add_argument("--precision", choices=SAMPLED_PRECISIONS, default=None,
                        help="single: the controller's generated C in float32 (the plant in double), sampled at "
                        "--sample-period (default: the law's dt), against the float64 controller at the same period")
    parser.add_argument("--force", action="store_true",
                        help=f"run even when the samples kept would exceed {MEMORY_LIMIT / 2**30:g} GiB")
    parser.set_defaults(handler=run)


def run(args) -> int:
    case = with_run_options(load_case(args.target), args)
    case.require_loop("simulated")
    if args.largest_period:
        return _run_largest_period(case, args)
    if args.sample_period is not None or args.precision is not None or args.delay:
        return _run_sampled(case, args)
    chosen = case.preset_values(args.preset)
    horizons = case.horizons
    t_final = args.t_final if args.t_final is not None else (horizons.t_final if horizons else None)
    adaptive = args.method == "adaptive" and not args.in_memory  # the adaptive integrator is compiled C
    dt = args.dt if args.dt is not None or adaptive else (horizons.dt if horizons else None)
    if t_final is None or (dt is None and not adaptive):
        raise ModelError(f"case {case.name!r} declares no horizons: pass --t-final and --dt")
    positive("--t-final", t_final)
    if dt is not None:
        positive("--dt", dt)
    # a horizon no run can take: at the law's step (the adaptive method's steps are not known before)
    steps("--t-final", t_final, dt if dt is not None else (horizons.dt if horizons else t_final / args.samples))
    if adaptive:
        if isinstance(args.samples, bool) or args.samples < 1:
            raise ModelError(f"--samples {args.samples!r} must be an integer >= 1")
        positive("--rtol", args.rtol)
        if not RTOL_RANGE[0] <= args.rtol < RTOL_RANGE[1]:
            raise ModelError(f"--rtol {args.rtol!r} must be in [{RTOL_RANGE[0]:g}, {RTOL_RANGE[1]:g}): below, double "
                             "precision cannot deliver it; at 1, a relative error as large as the state")
        positive("--atol", args.atol)
        if args.atol >= DEFAULT_LIMIT:
            raise ModelError(f"--atol {args.atol!r} must be < {DEFAULT_LIMIT:g}, the magnitude that counts as a "
                             "blow-up")
        if args.rtol / TOLERANCE_RATIO < 1e-14:
            raise ModelError(f"--rtol {args.rtol!r}: the error estimate runs at rtol/{TOLERANCE_RATIO:g}, below "
                             f"what double precision can deliver; use --rtol >= {1e-14 * TOLERANCE_RATIO:g}")
    if args.plot:  # the path and its format are checked before the run, so the run is never lost to them
        writable("--plot", plot_path("--plot", args.plot))
    parameters = {**chosen.parameters, **pairs(args.set, "set")}
    initial = {**chosen.initial_state, **pairs(args.init, "init")}
    broken = [row for row in case.design_check(parameters, preset=args.preset) if not row.holds]
    for row in broken:  # the run is still made: what happens outside the proof is worth seeing
        print(f"note: hypothesis {row}: the claims do not cover this run", file=sys.stderr)
    unknown = sorted(set(args.extra_properties) - set(CHECKS))
    if unknown:
        raise ModelError(f"--property {unknown}: unknown; known: {', '.join(CHECKS)}")
    wanted = [*case.properties, *(p for p in args.extra_properties if p not in case.properties)]
    check = check_draw(case, parameters=parameters, initial_state=initial or None, t_final=t_final, dt=dt,
                       properties=wanted, compiled=not args.in_memory, method="adaptive" if adaptive else "rk4",
                       rtol=args.rtol, atol=args.atol, samples=args.samples,
                       memory_limit=None if args.force else MEMORY_LIMIT)
    run_, results = check.run, check.results
    spacing = float(run_.t[1] - run_.t[0]) if run_.t.size > 1 else t_final
    summary = {"name": case.name, "t_final": t_final, "dt": dt if dt is not None else spacing,
               "preset": args.preset or case.preset, "method": check.method,
               **({"rtol": check.tolerances[0][0], "atol": check.tolerances[0][1],
                   "tolerances": [list(pair) for pair in check.tolerances],
                   "integrator": {k: v for k, v in run_.metadata["adaptive"].items() if not k.startswith("crossings")}}
                  if check.method == "adaptive" else {}),
               "samples": int(run_.t.size),
               "envelope_x_tilde_1_last_half": run_.envelope("x_tilde_1", t_final / 2) if "x_tilde_1" in run_
               else None,
               **({"envelope_joints_last_half": joints} if (joints := {
                   name: run_.envelope(name, t_final / 2) for name in _joint_errors(run_)}) else {}),
               "final": {k: float(v[-1]) for k, v in run_.signals.items()},
               "properties": {k: r.as_dict() for k, r in results.items()},
               "measured": {k: m.value for k, m in check.measurements.items()},
               "steps": list(check.steps), "simulations": check.simulations}
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
    else:
        envelope = summary["envelope_x_tilde_1_last_half"]
        shown = "" if envelope is None else f"; max|x_tilde_1| over the last half = {envelope:.4g}"
        if summary.get("envelope_joints_last_half"):
            shown += "; over the last half " + ", ".join(
                f"max|{name}| = {value:.4g}" for name, value in summary["envelope_joints_last_half"].items())
        if check.method == "adaptive":
            taken = run_.metadata["adaptive"]["accepted_steps"]
            how = (f"adaptive at rtol={args.rtol:g} atol={args.atol:g} and {TOLERANCE_RATIO:g}x smaller "
                   f"({taken} accepted steps, every one checked; {run_.t.size} samples kept)")
        else:
            how = f"rk4 at dt={dt:g} and dt/2"
        print(f"{case.name}: t_final={t_final:g} s, {how}{shown}")
        for result in results.values():
            print(f"  {result}")
        for measurement in check.measurements.values():
            print(f"  measured {measurement}")
    if args.plot:  # after the results are printed: they are kept even if the plot fails
        sys.stdout.flush()
        replaced = save_plot(run_, args.plot)
        print(f"plot: {args.plot}{' (replaced the existing file)' if replaced else ''}", file=sys.stderr)
    if check.outcome == HOLDS:
        return EXIT_OK
    return EXIT_UNKNOWN if check.outcome == INCONCLUSIVE else EXIT_FAILED


def _run_largest_period(case, args) -> int:
    """``--largest-period [--delay]``: :func:`dzsym.testing.sampled.largest_period` on this draw."""
    if args.sample_period is not None or args.precision is not None:
        raise ModelError("--largest-period finds the period itself: it takes neither --sample-period nor --precision")
    if case.horizons is None:
        raise ModelError(f"case {case.name!r} declares no horizons: --largest-period bisects from its step")
    if args.t_final is not None:
        positive("--t-final", args.t_final)
    chosen = case.preset_values(args.preset)
    parameters = {**chosen.parameters, **pairs(args.set, "set")}
    initial = {**chosen.initial_state, **pairs(args.init, "init")}
    found = largest_period(case, delay=args.delay, parameters=parameters, initial_state=initial or None,
                           t_final=args.t_final)
    if args.json:
        print(json.dumps({"name": case.name, **found.as_dict()}, indent=2))
    else:
        print(f"{case.name}: {found}")
    return EXIT_OK if found.kept is not None else EXIT_FAILED


def _run_sampled(case, args) -> int:
    """``--sample-period``, ``--delay``, ``--precision``: the sampled loop (:func:`dzsym.testing.sampled.check_sampled`)."""
    if args.delay and args.sample_period is None:
        raise ModelError("--delay needs --sample-period T or --largest-period (the delay is one sample)")
    horizons = case.horizons
    if args.sample_period is None and horizons is None:
        raise ModelError(f"case {case.name!r} declares no horizons: pass --sample-period")
    period = positive("--sample-period", args.sample_period if args.sample_period is not None else horizons.dt)
    t_final = args.t_final if args.t_final is not None else (horizons.check or horizons.t_final if horizons else None)
    if t_final is None:
        raise ModelError(f"case {case.name!r} declares no horizons: pass --t-final")
    positive("--t-final", t_final)
    steps("--t-final", t_final, period)
    if abs(round(t_final / period) * period - t_final) > 1e-9 * max(1.0, t_final):
        raise ModelError(f"--t-final {t_final!r} must be a whole number of sample periods {period!r}")
    if args.plot:
        writable("--plot", plot_path("--plot", args.plot))
    chosen = case.preset_values(args.preset)
    parameters = {**chosen.parameters, **pairs(args.set, "set")}
    initial = {**chosen.initial_state, **pairs(args.init, "init")}
    for row in (row for row in case.design_check(parameters, preset=args.preset) if not row.holds):
        print(f"note: hypothesis {row}: the claims do not cover this run", file=sys.stderr)
    precision = args.precision or "double"
    check = check_sampled(case, period=period, delay=args.delay, precision=precision, parameters=parameters,
                          initial_state=initial or None, t_final=t_final)
    if args.json:
        print(json.dumps({"name": case.name, "t_final": t_final, **check.as_dict()}, indent=2, default=str))
    else:
        hold = "zero-order hold" + (", one sample of delay" if args.delay else "")
        where = ("controller in float32 C, plant in double" if precision == "single" else "controller in double")
        print(f"{case.name}: t_final={t_final:g} s, sampled at T={period:g} s ({hold}; observer and estimates by "
              f"forward Euler at T; plant by RK4 at {check.substeps} and {2 * check.substeps} steps per period); "
              f"{where}")
        if check.command is not None:
            print(f"  {check.command}")
        for result in check.results.values():
            print(f"  {result}")
        if check.reference is not None:
            verdicts = ", ".join(f"{name} {r.outcome}" for name, r in check.reference.items())
            print(f"  float64 controller at the same period: {verdicts}")
        if check.skipped:
            print(f"  not read on a sampled run: {', '.join(check.skipped)} (the continuous law's pointwise rate; "
                  "`dzsym simulate` without --sample-period checks it)")
    if args.plot:
        sys.stdout.flush()
        replaced = save_plot(check.run, args.plot)
        print(f"plot: {args.plot}{' (replaced the existing file)' if replaced else ''}", file=sys.stderr)
    if check.outcome == HOLDS:
        return EXIT_OK
    return EXIT_UNKNOWN if check.outcome == INCONCLUSIVE else EXIT_FAILED


def _joint_errors(run_) -> list:
    """A multi-input loop's joint tracking errors the run has: ``q_tilde_1``, ``q_tilde_2``, ..."""
    names, j = [], 1
    while f"q_tilde_{j}" in run_:
        names.append(f"q_tilde_{j}")
        j += 1
    return names
