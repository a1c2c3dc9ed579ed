"""``dzsym simulate``: run one law's closed loop with changed parameters and check its claimed properties."""

from __future__ import annotations

import argparse
import json
import sys

from dzsym.cli.options import add_preset, pairs, positive, steps, writable
from dzsym.errors import ModelError
from dzsym.load import load_case
from dzsym.simulate.integrate import DEFAULT_LIMIT, MEMORY_LIMIT, RTOL_RANGE, simulate
from dzsym.simulate.plots import plot_path, save_plot
from dzsym.status import EXIT_FAILED, EXIT_OK, EXIT_UNKNOWN
from dzsym.testing.properties import CHECKS, HOLDS, INCONCLUSIVE, check_draw, check_pair

__all__ = ["register", "run"]

#: How much tighter the tolerances of the run that estimates ``--method adaptive``'s error are.
TOLERANCE_RATIO = 10.0


def register(commands) -> None:
    parser = commands.add_parser(
        "simulate", help="simulate a law's closed loop and check its claimed properties",
        description="Simulate one law's closed loop (a bundled NAME or a law FILE) with changed parameters,\n"
        "print the envelopes and the claimed properties (run at dt and dt/2: each with its margin and\n"
        "numerical-error estimate) and the time to enter 2x Omega_eps, optionally plot or print JSON.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym simulate sato2005 --set b_r=0.6 --set b_l=-0.7 --t-final 5\n"
        "  dzsym simulate wang2004 --set epsilon=0.01 --plot w.png\n"
        "  dzsym simulate jasim_t1 --preset paper --json\n"
        "  dzsym simulate jasim_t1 --preset paper --set Phi_max=0.3 --init Phihat=0.2 --property dissipation_windows\n"
        "  dzsym simulate my_law.py --plot my_law.png\n"
        "  dzsym simulate jasim_t2 --method adaptive --rtol 1e-8 --atol 1e-10 --dt 0.01\n\n"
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
                        help="RK4 step, or the output spacing of --method adaptive (default: the law's)")
    parser.add_argument("--method", choices=("rk4", "adaptive"), default="rk4",
                        help="fixed-step RK4 (default; run at dt and dt/2) or the compiled adaptive Dormand-Prince 5(4) "
                        "with the law's switching surfaces located as events (run at rtol, atol and at a tenth "
                        "of them: the pair estimates the error)")
    parser.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance of --method adaptive (1e-6)")
    parser.add_argument("--atol", type=float, default=1e-8, help="absolute tolerance of --method adaptive (1e-8)")
    add_preset(parser)
    parser.add_argument("--property", action="append", default=[], metavar="NAME", dest="extra_properties",
                        help="check this property too (repeatable), e.g. dissipation_windows, the windowed form "
                        "V(t2) + int_t1^t2 k_d s_eps^2 <= V(t1) that no bundled law claims")
    parser.add_argument("--plot", metavar="FILE", help="save x_tilde_1, s, v and V to this file, in the format its "
                        "extension names (.png, .pdf, .svg, ...); an existing file is replaced whole, keeping its mode")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--in-memory", action="store_true", help="do not compile to C")
    parser.add_argument("--force", action="store_true",
                        help=f"run even when the samples kept would exceed {MEMORY_LIMIT / 2**30:g} GiB")
    parser.set_defaults(handler=run)


def run(args) -> int:
    case = load_case(args.target)
    case.require_loop("simulated")
    chosen = case.preset_values(args.preset)
    horizons = case.horizons
    t_final = args.t_final if args.t_final is not None else (horizons.t_final if horizons else None)
    dt = args.dt if args.dt is not None else (horizons.dt if horizons else None)
    if t_final is None or dt is None:
        raise ModelError(f"case {case.name!r} declares no horizons: pass --t-final and --dt")
    positive("--t-final", t_final)
    positive("--dt", dt)
    steps("--t-final", t_final, dt)
    if args.method == "adaptive":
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
    if args.method == "adaptive":
        # The error estimate: the same draw at a tenth of the tolerances, sampled at the same times.
        runs = [simulate(case.require_loop("simulated"), t_final=t_final, dt=dt, parameters=parameters,
                         initial_state=initial or None, compiled=not args.in_memory,
                         memory_limit=None if args.force else MEMORY_LIMIT, method=args.method,
                         rtol=args.rtol / scale, atol=args.atol / scale) for scale in (1, TOLERANCE_RATIO)]
        check = check_pair(case, *runs, properties=wanted)
    else:
        check = check_draw(case, parameters=parameters, initial_state=initial or None, t_final=t_final, dt=dt,
                           properties=wanted, compiled=not args.in_memory)
    run_, results = check.run, check.results
    summary = {"name": case.name, "t_final": t_final, "dt": dt, "preset": args.preset or case.preset,
               "method": args.method, **({"rtol": args.rtol, "atol": args.atol,
                                          "integrator": {k: v for k, v in run_.metadata["adaptive"].items()
                                                         if not k.startswith("crossings")}}
                                         if args.method == "adaptive" else {}),
               "envelope_x_tilde_1_last_half": run_.envelope("x_tilde_1", t_final / 2) if "x_tilde_1" in run_
               else None,
               "final": {k: float(v[-1]) for k, v in run_.signals.items()},
               "properties": {k: r.as_dict() for k, r in results.items()},
               "measured": {k: m.value for k, m in check.measurements.items()},
               "steps": list(check.steps), "simulations": check.simulations}
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
    else:
        envelope = summary["envelope_x_tilde_1_last_half"]
        shown = "" if envelope is None else f"; max|x_tilde_1| over the last half = {envelope:.4g}"
        how = f", adaptive rtol={args.rtol:g} atol={args.atol:g}" if args.method == "adaptive" else ""
        print(f"{case.name}: t_final={t_final:g} s, dt={dt:g}{how}{shown}")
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
