"""The main job, ``dzsym check``, as data: every stage for a set of cases in one JSON-able dictionary.

:func:`run_checks` verifies the cases' claims, runs their weakest-condition studies, checks their
generated code (against a committed folder, or by generating and compiling it), runs the papers'
experiments on a short horizon and the property checks on a few random draws per case, and
returns a *results* dictionary; the HTML and Markdown reports (:mod:`dzsym.report.html`,
:mod:`dzsym.report.markdown`) render only that dictionary, so a report can be rebuilt from
``results.json`` without rerunning anything.

Notes
-----
Every section and every row has a ``status`` (:mod:`dzsym.status`): ``pass``, ``FAIL``, ``unknown``
or ``skipped``. The overall status is the worst part's; :func:`exit_code` maps it to the CLI's
exit code. Formulas are stored both as LaTeX (for Markdown) and as presentation MathML (for
HTML); figures as base64-encoded PNG.

The horizons are short (each case's ``horizons.check``, each experiment's ``check_t_final``) to
keep the whole run under a minute or two: their numbers are not the papers' (see
docs/EXPERIMENTS.md for those). Each property draw is run twice (the adaptive integrator at two tolerances)
(:func:`dzsym.testing.properties.check_draw`): a failure within 4x its numerical-error estimate is
``unknown`` (inconclusive), never ``pass``.
"""

from __future__ import annotations

import base64
import datetime
import io
import math
import platform
import tempfile
import time
from importlib import metadata
from pathlib import Path

import numpy as np

from dzsym.codegen.build import CompilerNotFound, build_shared_library, find_c_compiler
from dzsym.codegen.config import c_basename
from dzsym.codegen.emit import check as check_generated_files
from dzsym.codegen.emit import generate
from dzsym.codegen.functions import loop_functions
from dzsym.derive.formulas import formula_latex, formula_mathml
from dzsym.errors import CodegenError, ModelError, SimulationError
from dzsym.experiments.common import figure
from dzsym.load import law_name
from dzsym.mutate import run_mutants
from dzsym.prove.certificates import certify
from dzsym.prove.record import grouped_residual, verdict_dict
from dzsym.prove.suite import claims_of, verify
from dzsym.prove.weakest import run_weakest_studies
from dzsym.status import STATUSES, combine_status
from dzsym.status import exit_code as status_exit_code
from dzsym.sweep.sampled import monitor_sweep
from dzsym.sweep.search import DrawSpace
from dzsym.testing.properties import HOLDS, INCONCLUSIVE, check_draw, check_rate_at_states, combine_outcomes
from dzsym.testing.sampled import check_sampled, largest_period
from dzsym.testing.strategies import case_samples

__all__ = [
    "OPT_IN",
    "SECTIONS",
    "STATUSES",
    "check_deploy",
    "check_experiments",
    "check_generated",
    "check_mutation",
    "check_properties",
    "check_verify",
    "check_weakest",
    "combine_status",
    "deploy_monitor_text",
    "exit_code",
    "figure_png",
    "results_from_verdicts",
    "run_checks",
    "section_summary",
    "verdict_entry",
]

#: The sections of a check, in the order they run and are reported.
SECTIONS = ("verify", "weakest", "generated", "experiments", "properties", "mutation", "deploy")
#: The sections that run only when asked for (``mutation`` takes minutes: every mutant of every law;
#: ``deploy`` a float32 run and two bisections of the sample period per law).
OPT_IN = ("mutation", "deploy")
#: The horizon of the deploy section's runs: at most each law's check horizon, at most this.
DEPLOY_HORIZON = 0.5
#: How often the deploy section halves a law's step that already breaks a property (docs/DEPLOY.md).
DEPLOY_HALVINGS = 2
#: The draws the deploy section's bisection of the sample period decides over: the law's own, then the
#: first random draws of ``dzsym sweep`` (seed 0); a period is kept when every draw keeps every property.
DEPLOY_PERIOD_DRAWS = 3
#: The random draws (seed 0) the runtime monitor watches in the deploy section, at the law's step.
DEPLOY_MONITOR_DRAWS = 4
#: How each opt-in section is asked for.
_ASK = {"mutation": "dzsym check --mutate: minutes, every mutant of every law",
        "deploy": "dzsym check --deploy: a float32 run and two bisections of the sample period per law"}


def exit_code(results: dict) -> int:
    """The CLI exit code of a results dictionary: 0 pass, 1 something failed, 2 something undecided."""
    return status_exit_code(results["status"])


def figure_png(fig, *, dpi: int = 80) -> str:
    """A matplotlib figure as base64-encoded PNG text (the figure is closed afterwards)."""
    import matplotlib.pyplot as plt  # deferred: matplotlib is 0.4 s of every dzsym command's start-up

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _formula(name: str, expr) -> dict:
    return {"name": name, "latex": formula_latex(expr), "mathml": formula_mathml(expr), "text": str(expr)}


def verdict_entry(verdict) -> dict:
    """One claim's row: :func:`dzsym.report.record.verdict_dict` plus its formulas and regions.

    Parameters
    ----------
    verdict : dzsym.prove.verdict.Verdict

    Returns
    -------
    dict
        With ``formulas``: ``V'`` (the left side), ``W`` (the bound) and ``V' - W`` (the residual,
        grouped by its nonsmooth atoms), each as ``latex``, ``mathml`` and ``text``; and
        ``region_list``: the nonsmooth case split with each region's verdict.
    """
    entry = verdict_dict(verdict)
    entry["formulas"] = [_formula("V'", verdict.lhs), _formula("W", verdict.bound),
                         _formula("V' - W", grouped_residual(verdict))]
    entry["region_list"] = [{"conditions": r.conditions, "verdict": r.verdict, "method": r.method,
                             "seconds": round(r.seconds, 4)} for r in verdict.regions]
    return entry


def _section(status, started, **fields) -> dict:
    return {"status": status, "seconds": round(time.perf_counter() - started, 3), **fields}


def _skipped(reason="skipped on request") -> dict:
    return {"status": "skipped", "seconds": 0.0, "note": reason}


def _tick(progress, section, done, total, message):
    if progress is not None:
        progress(section, done, total, message)


def _agreement_entry(agreement) -> dict:
    return {"derivation": agreement.derivation, "status": "pass" if agreement.holds else "FAIL",
            "worst": agreement.worst, "state": agreement.state, "points": agreement.points,
            "tolerance": agreement.tolerance, "text": str(agreement)}


def check_verify(cases, *, settings=None, progress=None, jobs: int = 1, certificates=None) -> dict:
    """Decide every claim of ``cases`` (``dzsym verify``); ``claims`` holds one :func:`verdict_entry` each.

    ``agreement`` holds, per case with a loop, the check that the derivation it proves is the
    loop it simulates (:func:`dzsym.derive.case.check_agreement`); ``design`` each hypothesis of the
    claims at the loop's design values (:meth:`dzsym.derive.case.Case.design_check`): a design value
    that breaks one fails the section. With ``certificates`` (a folder), a certificate is written there for
    every proved claim and checked (:func:`dzsym.prove.certificates.certify`): each entry's ``certificate``
    says how many regions it certifies and how many rest on a solver's word.
    """
    started = time.perf_counter()
    pairs = claims_of(cases)
    decided = []
    agreement = [_agreement_entry(a) for case in cases for a in case.agreement()]
    design = [{"case": case.name, "hypothesis": row.name, "derivation": row.derivation, "relation": row.relation,
               "status": "pass" if row.holds else "FAIL", "values": row.values, "text": str(row)}
              for case in cases for row in case.design_check()]

    def done(verdict):
        decided.append(verdict)
        _tick(progress, "verify", len(decided), len(pairs),
              f"{verdict.claim_id}: {verdict.verdict} ({verdict.status}, {verdict.seconds:.1f} s)")

    _tick(progress, "verify", 0, len(pairs), "deciding the claims")
    # The rows in the order the claims are declared, whatever order parallel workers finish in.
    verdicts = verify(pairs, settings=settings, progress=done, jobs=jobs)
    entries = [verdict_entry(v) for v in verdicts]
    if certificates is not None:
        _tick(progress, "verify", len(pairs), len(pairs), "writing and checking the proof certificates")
        laws = {d.name: law_name(case) for case in cases for d in case.derivations}
        found = certify(pairs, verdicts, certificates, law_of=lambda d: laws[d.name], jobs=jobs)
        for entry in entries:
            entry["certificate"] = found.get((entry["derivation"], entry["id"]))
    statuses = [e["status"] for e in entries] + [a["status"] for a in agreement] + [d["status"] for d in design]
    return _section(combine_status(statuses), started, claims=entries, agreement=agreement, design=design)


def check_weakest(cases, *, settings=None, progress=None) -> dict:
    """The weakest-condition studies the cases declare (``dzsym verify --weakest``)."""
    studies = [study for case in cases for study in case.studies]
    if not studies:
        return _skipped("no weakest-condition studies declared")
    started = time.perf_counter()
    _tick(progress, "weakest", 0, len(studies), "bisecting the design conditions")

    done = []

    def report(row):
        done.append(row)
        shown = "n/a" if row["weakest"] is None else f"{row['weakest']:.4g}"
        _tick(progress, "weakest", len(done), len(studies), f"{row['study']}: {row['parameter']} >= {shown}")

    rows = run_weakest_studies(studies, settings, progress=report)
    return _section(combine_status(r["status"] for r in rows), started, studies=rows)


def check_generated(cases, root=None, *, progress=None) -> dict:
    """The cases' generated code: compared with the committed folder ``root``, or generated and compiled.

    With ``root`` (the checkout's ``generated/`` for the bundled laws), the code is regenerated into
    a temporary folder and compared file by file. Without one (a user's law), it is generated and
    compiled into a temporary folder, which shows the law goes through code generation and the
    compiler (no compiler: ``unknown``, saying so).
    """
    started = time.perf_counter()
    names = [case.name for case in cases if case.loop is not None]
    looped = [case for case in cases if case.loop is not None]
    if not looped:
        return _skipped("no closed loop declared")
    if root is not None:
        root = Path(root)
        _tick(progress, "generated", 0, 1, f"regenerating and comparing with {root}")
        if not root.is_dir():
            _tick(progress, "generated", 1, 1, f"{root} not found")
            return _section("unknown", started, root=str(root), derivations=names, stale=[],
                            note=f"{root} does not exist: pass --generated DIR")
        stale = check_generated_files(looped, root)
        _tick(progress, "generated", 1, 1, "fresh" if not stale else f"{len(stale)} stale files")
        note = "" if not stale else "run `dzsym generate` to refresh it"
        return _section("FAIL" if stale else "pass", started, root=str(root), derivations=names,
                        stale=stale, note=note)
    _tick(progress, "generated", 0, 1, "generating and compiling the C")
    with tempfile.TemporaryDirectory(prefix="dzsym-check-generate-") as scratch:
        written = generate(looped, scratch)
        try:
            for case in looped:
                functions = loop_functions(case.loop)
                build_shared_library(list(functions.functions().values()), c_basename(case.loop.name))
        except CompilerNotFound as missing:
            status, note = "unknown", f"generated {len(written)} files; not compiled: {missing}"
        except CodegenError as error:
            status, note = "FAIL", f"the generated C did not compile: {error}"
        else:
            status, note = "pass", f"generated {len(written)} files and compiled them; no committed folder to compare"
    _tick(progress, "generated", 1, 1, note)
    return _section(status, started, root="", derivations=names, stale=[], note=note)


def check_experiments(experiments, *, progress=None) -> dict:
    """Each experiment on its short horizon (``check_t_final``): measured beside reported, and the figures.

    An experiment fails when it raises (a blow-up) or measures a non-finite number; the reported
    values are envelopes read from the papers, shown beside the measured ones, not compared.
    """
    if not experiments:
        return _skipped("no experiments declared")
    started = time.perf_counter()
    runs = []
    _tick(progress, "experiments", 0, len(experiments), "simulating the papers' experiments")
    for experiment in experiments:
        name, t_final = experiment.name, experiment.check_t_final
        begun = time.perf_counter()
        try:
            result = experiment.run(t_final=t_final, dt=1e-4)
        except SimulationError as error:
            runs.append({"name": name, "status": "FAIL", "t_final": t_final, "error": str(error),
                         "measured": {}, "reported": {}, "settings": {}, "figures": {}})
        else:
            finite = all(isinstance(v, (int, float)) and math.isfinite(v) for v in result.measured.values())
            runs.append({
                "name": name, "status": "pass" if finite else "FAIL", "t_final": t_final,
                "seconds": round(time.perf_counter() - begun, 3),
                "measured": {k: float(v) for k, v in result.measured.items()},
                "reported": dict(result.reported), "settings": {k: str(v) for k, v in result.settings.items()},
                "figures": {key: figure_png(fig) for key, fig in result.figures.items()},
                "error": "" if finite else "non-finite measurements",
            })
        _tick(progress, "experiments", len(runs), len(experiments), f"{name} ({t_final:g} s): {runs[-1]['status']}")
    return _section(combine_status(r["status"] for r in runs), started, runs=runs)


def _property_figure(traces):
    fig, axes = figure(1, len(traces), figsize=(3.0 * len(traces), 2.6), squeeze=False)
    axes = list(axes.flat)
    for ax, (name, runs) in zip(axes, traces.items()):
        for index, (t, v) in enumerate(runs):
            ax.plot(t, v, lw=0.8, label=f"draw {index + 1}")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_yscale("log")
    axes[0].set_ylabel("V(t)", fontsize=8)
    axes[0].legend(fontsize=7)
    fig.suptitle("Lyapunov function along each random draw", fontsize=10)
    return fig


def check_properties(cases, *, draws: int = 2, seed: int = 0, progress=None) -> dict:
    """Each case's claimed properties (:func:`dzsym.testing.properties.check_case`) on a few random draws.

    Parameters
    ----------
    cases : sequence of Case
        Those with claimed properties are run, each over its ``horizons.check`` seconds at its ``dt``.
    draws : int
        Random dead zones, initial states and estimates per case (the property tests' strategy).
    seed : int
        The hypothesis seed of the draws (reproducible).
    """
    if draws < 1:
        raise ModelError(f"draws={draws!r} must be >= 1")
    tested = [case for case in cases if case.properties]
    if not tested:
        return _skipped("no claimed properties declared")
    started = time.perf_counter()
    laws, traces = [], {}
    total = draws * len(tested)
    _tick(progress, "properties", 0, total, "simulating random draws")
    for case in tested:
        name, t_final, dt = case.name, case.horizons.check, case.horizons.dt
        wanted = list(case.properties)
        rows, traces[name] = [], []
        for draw in case_samples(case, draws, seed=seed):
            row = {"parameters": draw.parameters, "initial_state": draw.initial_state, "results": {}, "error": ""}
            try:
                found = check_draw(case, parameters=draw.parameters, initial_state=draw.initial_state,
                                   t_final=t_final, dt=dt, properties=wanted, compiled=False)
            except SimulationError as error:
                row.update(status="FAIL", error=str(error))
            else:
                run, results, outcome = found.run, found.results, found.outcome
                if "rate" in wanted:  # the pointwise claim between the states the run visits, too
                    results = {**results, "rate at states": check_rate_at_states(case, draw)}
                    outcome = combine_outcomes(r.outcome for r in results.values())
                row["results"] = {k: {"holds": r.holds, "outcome": r.outcome, "measured": r.measured,
                                      "allowed": r.allowed, "margin": r.margin, "error": r.error,
                                      "tolerance": r.tolerance, "source": r.source, "signal": r.signal,
                                      "detail": r.detail} for k, r in results.items()}
                row["status"] = "pass" if outcome == HOLDS else "unknown" if outcome == INCONCLUSIVE else "FAIL"
                if "V" in run:
                    traces[name].append((run.t, np.maximum(run["V"], 1e-12)))
            rows.append(row)
            done = sum(len(law["draws"]) for law in laws) + len(rows)
            _tick(progress, "properties", done, total, f"{name} draw {len(rows)}: {row['status']}")
        laws.append({"name": name, "t_final": t_final, "dt": dt, "properties": wanted, "draws": rows,
                     "status": combine_status(r["status"] for r in rows),
                     "note": "each draw run twice (adaptive, at two tolerances): margin (allowed - measured) and its numerical-error "
                     "estimate; a failure within 4x that estimate is inconclusive"})
    figures = {"properties_V": figure_png(_property_figure({k: v for k, v in traces.items() if v}))} \
        if any(traces.values()) else {}
    return _section(combine_status(law["status"] for law in laws), started, draws=draws, seed=seed,
                    laws=laws, figures=figures)


def check_mutation(cases, *, jobs: int = 1, progress=None) -> dict:
    """The mutation score of each case with a law (:func:`dzsym.mutate.run_mutants`, every stage).

    ``pass`` when every mutant that changes the loop is killed by some stage, ``unknown`` when some
    survive: a survivor is a gap in the checks, not a fault of the law.
    """
    mutated = [case for case in cases if case.law is not None and case.rebuild is not None and case.loop is not None]
    if not mutated:
        return _skipped("no case declares a law to mutate (Case law=... and rebuild=...)")
    started = time.perf_counter()
    laws = []
    for index, case in enumerate(mutated):
        _tick(progress, "mutation", index, len(mutated), f"{case.name}: mutating")
        report = run_mutants(case, jobs=jobs)
        data = report.as_dict()
        data["status"] = "pass" if not report.survivors else "unknown"
        laws.append(data)
    _tick(progress, "mutation", len(mutated), len(mutated), "done")
    return _section(combine_status(law["status"] for law in laws), started, laws=laws,
                    note="each mutant (one edit of the law) rebuilt as proof and loop and run through the input "
                    "checks, the proof, the property checks, a short sweep and, for survivors, a harsher run")


def deploy_monitor_text(law) -> str:
    """The deploy row's runtime monitor: its false alarms, and which out-of-model runs it detected."""
    monitor = law.get("monitor")
    if not monitor:
        return ""
    if "error" in monitor:
        return f"not built: {monitor['error']}"
    outside = monitor["out_of_model"]
    detected = [k for k, v in outside.items() if v.get("fired")]
    broken = [k for k, v in outside.items() if v.get("broken") or "blow_up" in v]
    return (f"{len(monitor['false_alarms'])} false alarms on {monitor['samples']} draws; out of the model "
            f"({', '.join(outside)}): detected {', '.join(detected) if detected else 'none'}"
            f"; a sampled property broken on {', '.join(broken) if broken else 'none'}")


def check_deploy(cases, *, progress=None) -> dict:
    """Per law: the float32 controller's command error and verdicts, and the largest sample period (docs/DEPLOY.md).

    Each law with a loop and horizons, over ``min(horizons.check,`` :data:`DEPLOY_HORIZON` ``)``: the float32
    controller sampled at the law's step against the float64 one (:func:`dzsym.testing.sampled.check_sampled`),
    the largest period keeping every property with a zero-order hold and with one sample of delay, by
    bisection over :data:`DEPLOY_PERIOD_DRAWS` draws (:func:`dzsym.testing.sampled.largest_period`), and
    the runtime monitor on :data:`DEPLOY_MONITOR_DRAWS` random draws and on the runs the declaration
    excludes (:func:`dzsym.sweep.sampled.monitor_sweep`). ``pass`` when float32 keeps every property
    float64 keeps, a period keeps them all and the monitor raised no false alarm; ``unknown`` otherwise
    (a finding about the target, not the proof); ``skipped`` without a C compiler (float32 C has no
    in-memory stand-in). A law whose monitor cannot be built (a true parameter without a declared
    range) has the reason in its row.
    """
    deployed = [case for case in cases if case.loop is not None and case.horizons is not None and case.properties]
    if not deployed:
        return _skipped("no case declares a loop with horizons and properties")
    # A sampled controller holds one command between samples: laws with several input channels are not run.
    several = [case.name for case in deployed if case.loop.multi_input]
    deployed = [case for case in deployed if not case.loop.multi_input]
    if not deployed:
        return _skipped(f"the sampled runs hold one command; {', '.join(several)} has several input channels")
    if find_c_compiler() is None:
        return _skipped("no C compiler: the float32 controller is compiled C")
    started = time.perf_counter()
    laws = []
    for index, case in enumerate(deployed):
        _tick(progress, "deploy", index, len(deployed), f"{case.name}: float32 and sample periods")
        horizon = min(case.horizons.check or case.horizons.t_final, DEPLOY_HORIZON)
        try:
            single = check_sampled(case, period=case.horizons.dt, precision="single", t_final=horizon)
        except SimulationError as error:
            laws.append({"name": case.name, "t_final": horizon, "status": "FAIL", "error": str(error)})
            continue
        space = DrawSpace(case)
        rng = np.random.default_rng(0)
        draws = [(None, None), *((d.parameters, d.initial_state) for d in
                                 (space.to_draw(space.random(rng), i) for i in range(DEPLOY_PERIOD_DRAWS - 1)))]
        periods = {delay: largest_period(case, delay=delay, t_final=horizon, below=DEPLOY_HALVINGS, draws=draws)
                   for delay in (False, True)}
        try:
            watched = monitor_sweep(case, samples=DEPLOY_MONITOR_DRAWS, period=case.horizons.dt, t_final=horizon)
            monitor = {**watched.as_dict(), "text": str(watched)}
        except (ModelError, CodegenError) as error:  # a law whose monitor cannot be built says why
            monitor = {"error": str(error)}
        float32 = {k: r.outcome for k, r in single.results.items()}
        float64 = {k: r.outcome for k, r in single.reference.items()}
        lost = sorted(k for k in float32 if float32[k] != HOLDS and float64.get(k) == HOLDS)
        kept = all(found.kept is not None for found in periods.values())
        laws.append({"name": case.name, "t_final": horizon, "period": case.horizons.dt,
                     "command": single.command.as_dict(), "command_text": str(single.command),
                     "float32": float32, "float64": float64, "lost_to_float32": lost,
                     "largest_period": periods[False].as_dict(), "largest_period_text": str(periods[False]),
                     "largest_period_delay": periods[True].as_dict(),
                     "largest_period_delay_text": str(periods[True]), "monitor": monitor,
                     "status": "pass" if not lost and kept and not monitor.get("false_alarms") else "unknown"})
    _tick(progress, "deploy", len(deployed), len(deployed), "done")
    return _section(combine_status(law["status"] for law in laws), started, laws=laws,
                    note=f"each law over min(its check horizon, {DEPLOY_HORIZON:g} s): the float32 controller sampled "
                    "at the law's step against float64 at the same period; the largest sample period keeping "
                    "every property (zero-order hold; with one sample of delay), by bisection over "
                    f"{DEPLOY_PERIOD_DRAWS} draws (the law's own and the first random ones of dzsym sweep); the "
                    f"runtime monitor at the law's step on {DEPLOY_MONITOR_DRAWS} random draws (its false alarms: "
                    "alarms on draws that keep every property) and on three runs the declaration excludes")


def section_summary(name: str, section: dict) -> str:
    """A few words on a section's outcome (``"8 / 8 claims pass"``, ``"fresh"`` ...)."""
    if section["status"] == "skipped":
        note = section.get("note", "")
        return f"skipped: {note}" if note and note != "skipped on request" else "skipped"
    if name == "generated" and not section.get("root"):
        return section.get("note", "").split(";")[0]
    if name == "verify":
        claims = section["claims"]
        return f"{sum(c['status'] == 'pass' for c in claims)} / {len(claims)} claims pass"
    if name == "weakest":
        return f"{len(section['studies'])} studies"
    if name == "generated":
        return "fresh" if not section["stale"] else f"{len(section['stale'])} stale files"
    if name == "experiments":
        return f"{sum(r['status'] == 'pass' for r in section['runs'])} / {len(section['runs'])} ran"
    if name == "mutation":
        return ", ".join(f"{law['case']} {100 * law['score']['any']:.0f}% killed, properties alone "
                         f"{100 * law['properties_of_runnable']:.0f}%" for law in section["laws"])
    if name == "deploy":
        def alarms(law):
            monitor = law.get("monitor") or {}
            return f", {len(monitor['false_alarms'])} false alarms" if "false_alarms" in monitor else ""
        return ", ".join(f"{law['name']} T <= {law['largest_period']['kept']:.3g} s{alarms(law)}"
                         if law.get("largest_period", {}).get("kept") is not None else f"{law['name']} {law['status']}"
                         for law in section["laws"])
    draws = [d for law in section["laws"] for d in law["draws"]]
    return f"{sum(d['status'] == 'pass' for d in draws)} / {len(draws)} draws hold"


def _environment() -> dict:
    versions = {}
    for package in ("dzsym", "sympy", "z3-solver", "casadi", "numpy", "hypothesis"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    compiler = find_c_compiler()
    return {"python": platform.python_version(), "platform": platform.platform(), **versions,
            "c_compiler": compiler or "none (compiled code not used: no C compiler found)"}


def _assemble(sections: dict, seconds: float, *, partial: bool = False) -> dict:
    status = combine_status(section["status"] for section in sections.values())
    results = {
        "schema": 1,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "environment": _environment(),
        "seconds": round(seconds, 3),
        "status": status,
        "sections": sections,
    }
    if partial:
        results["partial"] = True
    results["exit_code"] = exit_code(results)
    return results


def run_checks(cases, *, experiments=(), skip=(), draws: int = 2, seed: int = 0, settings=None,
               generated=None, progress=None, on_section=None, jobs: int = 1, include=(),
               certificates=None) -> dict:
    """Run every section of ``dzsym check`` for ``cases`` and return the results dictionary.

    Parameters
    ----------
    cases : sequence of Case
    experiments : sequence, optional
        Experiments with ``name``, ``check_t_final`` and ``run(t_final=, dt=, compiled=)``
        (:func:`dzsym.load.bundled_experiments`).
    skip : iterable of str
        Sections (of :data:`SECTIONS`) not to run; they are reported as ``skipped``.
    include : iterable of str
        Sections of :data:`OPT_IN` to run too (``"mutation"``); the others are reported as skipped.
    draws, seed : int
        Random draws per case for the property checks, and their seed.
    settings : dzsym.prove.check.ProverSettings, optional
        Prover settings for ``verify`` and ``weakest``.
    generated : path, optional
        The committed generated folder to compare with (see :func:`check_generated`).
    progress : callable, optional
        ``progress(section, done, total, message)``, called as the work advances.
    jobs : int
        Processes the claims are decided in (:func:`dzsym.prove.suite.verify`), and the mutants run in.
    on_section : callable, optional
        ``on_section(results)`` after each section, with the results so far (``"partial": True``,
        the sections not run yet ``skipped``): what an interrupted run keeps.
    certificates : path, optional
        A folder for the proof certificates of the proved claims (:func:`check_verify`).

    Returns
    -------
    dict
        ``{"schema", "created", "environment", "seconds", "status", "exit_code", "sections"}``; see
        the module notes.
    """
    unknown = sorted(set(skip) - set(SECTIONS))
    if unknown:
        raise ModelError(f"cannot skip {unknown}: the sections are {', '.join(SECTIONS)}")
    stray = sorted(set(include) - set(OPT_IN))
    if stray:
        raise ModelError(f"cannot include {stray}: the sections run on request are {', '.join(OPT_IN)}")
    started = time.perf_counter()
    runners = {
        "verify": lambda: check_verify(cases, settings=settings, progress=progress, jobs=jobs,
                                       certificates=certificates),
        "weakest": lambda: check_weakest(cases, settings=settings, progress=progress),
        "generated": lambda: check_generated(cases, generated, progress=progress),
        "experiments": lambda: check_experiments(experiments, progress=progress),
        "properties": lambda: check_properties(cases, draws=draws, seed=seed, progress=progress),
        "mutation": lambda: check_mutation(cases, jobs=jobs, progress=progress),
        "deploy": lambda: check_deploy(cases, progress=progress),
    }
    sections = {}
    for name in SECTIONS:
        if name in OPT_IN and name not in include:
            sections[name] = _skipped(f"not asked for ({_ASK[name]})")
        else:
            sections[name] = _skipped() if name in skip else runners[name]()
        if on_section is not None and name != SECTIONS[-1]:
            pending = {later: _skipped("not run: the check was interrupted before it") for later in SECTIONS
                       if later not in sections}
            on_section(_assemble({**sections, **pending}, time.perf_counter() - started, partial=True))
    return _assemble(sections, time.perf_counter() - started)


def results_from_verdicts(verdicts, *, sections=None) -> dict:
    """A results dictionary from verdicts already decided (other sections ``skipped`` unless given).

    The fast path to a report: ``results_from_verdicts(verify(claims_of([case])))``.
    """
    entries = [verdict_entry(v) for v in verdicts]
    built = {"verify": {"status": combine_status(e["status"] for e in entries),
                        "seconds": round(sum(v.seconds for v in verdicts), 3), "claims": entries}}
    built.update(sections or {})
    full = {name: built.get(name, _skipped("not part of this report")) for name in SECTIONS}
    return _assemble(full, sum(s["seconds"] for s in full.values()))
