"""``dzsym simulate`` and ``dzsym sweep``: run a bundled law's closed loop; sweep random dead zones."""

from __future__ import annotations

import argparse
import json

__all__ = ["register", "LOOPS"]

#: Bundled closed loops: name -> (module, builder keyword arguments, example name, dt, t_final).
LOOPS = {
    "wang2004": ("derivations.wang2004", {}, "wang2004", 2.5e-5, 2.0),
    "sato2005": ("derivations.sato2005", {}, "wang2004", 2.5e-5, 2.0),
    "jasim_t1": ("derivations.jasim_t1", {"sets": "consistent"}, "lugre_link", 1e-4, 12.0),
    "jasim_t2": ("derivations.jasim_t2", {"sets": "consistent"}, "lugre_link", 1e-4, 12.0),
}

#: Omega_eps is reached only asymptotically: it is checked on [t_final - 2, t_final] for runs of at
#: least this many seconds (the property tests' setting), and skipped (with a note) for shorter ones.
OMEGA_MIN_T_FINAL = 10.0


def _claims(run, t_final):
    from dzsym.testing.properties import LAW_PROPERTIES, check_claims

    wanted = [p for p in LAW_PROPERTIES[run.name] if p != "omega_eps" or t_final >= OMEGA_MIN_T_FINAL]
    return check_claims(run, t_after=t_final - 2.0, properties=wanted, tolerances={"omega_eps_tolerance": 1.0})


def register(commands) -> None:
    names = ", ".join(LOOPS)
    sim = commands.add_parser(
        "simulate", help="simulate a bundled law's closed loop and check its claims",
        description=f"Simulate one bundled closed loop ({names})\nwith changed parameters, print the "
        "envelopes and the claimed properties, optionally plot or print JSON.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym simulate sato2005 --set b_r=0.6 --set b_l=-0.7 --t-final 5\n"
        "  dzsym simulate wang2004 --set epsilon=0.01 --plot w.png\n"
        "  dzsym simulate jasim_t1 --sets paper --json\n\n"
        "exit codes: 0 every claimed property holds, 1 a property is violated or the run blew up, 64 bad input.",
    )
    sim.add_argument("name", choices=sorted(LOOPS))
    sim.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                     help="override a parameter (repeatable), e.g. --set m_r=1.25")
    sim.add_argument("--init", action="append", default=[], metavar="STATE=VALUE",
                     help="override an initial state (repeatable), e.g. --init x_1=0")
    sim.add_argument("--t-final", type=float, default=None, help="simulated seconds")
    sim.add_argument("--dt", type=float, default=None, help="RK4 step")
    sim.add_argument("--sets", choices=("consistent", "paper"), default="consistent",
                     help="projection sets of jasim_t1/jasim_t2")
    sim.add_argument("--plot", metavar="PNG", help="save x_tilde_1, s, v and V to this PNG")
    sim.add_argument("--json", action="store_true", help="print the results as JSON")
    sim.add_argument("--in-memory", action="store_true", help="do not compile to C")
    sim.set_defaults(handler=run_simulate)

    sweep = commands.add_parser(
        "sweep", help="random dead zones inside the example's bounds: worst case of each property",
        description="Run N random dead-zone draws (b_r, b_l, m inside the example's known bounds,\n"
        "initial states in a box, estimates in their sets) and report the worst case of each claimed property.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym sweep jasim_t1 --samples 20\n  dzsym sweep wang2004 --samples 5 --t-final 1 --seed 3\n\n"
        "exit codes: 0 every property held on every draw, 1 a draw violated one, 64 bad input.",
    )
    sweep.add_argument("name", choices=sorted(LOOPS))
    sweep.add_argument("--samples", type=int, default=10, help="number of random draws")
    sweep.add_argument("--t-final", type=float, default=None, help="simulated seconds per draw")
    sweep.add_argument("--seed", type=int, default=0, help="seed of the random draws (reproducible)")
    sweep.add_argument("--sets", choices=("consistent", "paper"), default="consistent",
                       help="projection sets of jasim_t1/jasim_t2")
    sweep.add_argument("--json", action="store_true", help="print the worst cases as JSON")
    sweep.set_defaults(handler=run_sweep)


def _pairs(items, what):
    from dzsym.errors import ModelError

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ModelError(f"--{what} {item!r} must be NAME=VALUE")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            raise ModelError(f"--{what} {item!r}: value {value!r} is not a number") from None
    return out


def _loop(name, sets):
    import importlib

    module, kwargs, example, dt, t_final = LOOPS[name]
    kwargs = dict(kwargs)
    if "sets" in kwargs:
        kwargs["sets"] = sets
    return importlib.import_module(module).closed_loop(**kwargs), example, dt, t_final


def run_simulate(args) -> int:
    from dzsym.simulate.integrate import simulate

    loop, _, dt, t_final = _loop(args.name, args.sets)
    t_final = args.t_final or t_final
    dt = args.dt or dt
    run = simulate(loop, t_final=t_final, dt=dt, parameters=_pairs(args.set, "set"),
                   initial_state=_pairs(args.init, "init") or None, compiled=not args.in_memory)
    results = _claims(run, t_final)
    summary = {"name": args.name, "t_final": t_final, "dt": dt,
               "envelope_x_tilde_1_last_half": run.envelope("x_tilde_1", t_final / 2),
               "final": {k: float(v[-1]) for k, v in run.signals.items()},
               "properties": {k: {"holds": r.holds, "measured": r.measured, "allowed": r.allowed, "detail": r.detail}
                              for k, r in results.items()}}
    if args.plot:
        from dzsym.experiments.common import figure

        fig, axes = figure(4, 1, figsize=(7, 8), sharex=True)
        for ax, key in zip(axes, ("x_tilde_1", "s", "v", "V")):
            ax.plot(run.t, run[key], lw=0.7)
            ax.set_ylabel(key)
        axes[-1].set_xlabel("t [s]")
        fig.savefig(args.plot, dpi=110, bbox_inches="tight")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{args.name}: t_final={t_final:g} s, dt={dt:g}; max|x_tilde_1| over the last half = "
              f"{summary['envelope_x_tilde_1_last_half']:.4g}")
        for result in results.values():
            print(f"  {result}")
    return 0 if all(r.holds for r in results.values()) else 1


def run_sweep(args) -> int:
    import numpy as np

    from dzsym.errors import ModelError, SimulationError
    from dzsym.model.examples import bundled_examples
    from dzsym.simulate.integrate import simulate
    from dzsym.testing.strategies import ESTIMATE_BOX, STATE_BOXES

    if args.samples < 1:
        raise ModelError(f"--samples {args.samples} must be >= 1")
    loop, example_name, dt, t_final = _loop(args.name, args.sets)
    example = bundled_examples()[example_name]
    t_final = args.t_final or t_final
    rng = np.random.default_rng(args.seed)
    bounds = example.bounds
    worst, failures = {}, 0
    from dzsym.simulate.integrate import projection_bounds

    for sample in range(args.samples):
        m = rng.uniform(*map(float, bounds.m))
        params = {"b_r": rng.uniform(*map(float, bounds.b_r)), "b_l": rng.uniform(*map(float, bounds.b_l)),
                  "m_r": m, "m_l": m}
        names = [str(s) for s in loop.states]
        init = {k: rng.uniform(lo, hi) for k, (lo, hi) in STATE_BOXES[example_name].items() if k in names}
        if "z_1" in init:
            init.update({n: init["z_1"] for n in names if n.startswith("z_")})
        sets = {str(loop.states[i]): b for i, b in projection_bounds(loop, loop.parameter_vector(params)).items()}
        for est in loop.laws["adaptation"]:
            init[est] = rng.uniform(*sets.get(est, ESTIMATE_BOX))
        try:
            results = _claims(simulate(loop, t_final=t_final, dt=dt, parameters=params, initial_state=init), t_final)
        except SimulationError as error:
            failures += 1
            print(f"  draw {sample}: {error}")
            continue
        for key, r in results.items():
            ratio = r.measured - r.allowed
            if key not in worst or ratio > worst[key][0]:
                worst[key] = (ratio, r, params)
    report = {k: {"holds": r.holds, "measured": r.measured, "allowed": r.allowed, "draw": p}
              for k, (_, r, p) in worst.items()}
    if args.json:
        print(json.dumps({"name": args.name, "samples": args.samples, "blow_ups": failures, "worst": report}, indent=2))
    else:
        print(f"{args.name}: {args.samples} draws, t_final={t_final:g} s, {failures} blow-ups; worst case of each property:")
        for key, (_, r, p) in worst.items():
            draw = ", ".join(f"{k}={v:.4g}" for k, v in p.items())
            print(f"  {r}\n      draw: {draw}")
    return 0 if failures == 0 and all(r.holds for _, r, _ in worst.values()) else 1
