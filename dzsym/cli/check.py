"""``dzsym check [NAME|FILE]`` (the main job) and ``dzsym report`` (rebuild the report from its results).

Exit codes, as every dzsym command: 0 everything passes, 1 something failed (a claim refuted, an
expected refutation proved, generated/ stale, a simulation blew up or a property is violated),
2 something is undecided and nothing failed, 64 bad usage. Progress goes to stderr (a live
``rich`` display on a terminal, one line per step otherwise); the summary, or ``--json``, to stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    TextColumn,
    TimeElapsedColumn,
)
from rich.table import Table

from dzsym.cli.options import MAX_SEED, TIMEOUT_WHY, add_run_options, count, default_jobs, positive, seed, with_run_options
from dzsym.errors import ModelError
from dzsym.load import bundled_experiments, bundled_generated_root, bundled_names, load_cases
from dzsym.pipeline import OPT_IN, SECTIONS, run_checks, section_summary
from dzsym.prove.check import MAX_QUERY_TIMEOUT, ProverSettings
from dzsym.report.build import prepare_out, read_results, write_partial_results, write_report
from dzsym.report.sweep_page import write_sweep_page
from dzsym.status import exit_code as status_exit_code

__all__ = ["DEFAULT_OUT", "register", "run_check", "run_report"]

#: The report folder, relative to the current directory.
DEFAULT_OUT = "dzsym-report"

CHECK_EPILOG = f"""what it does, in order (sections, for --skip):
  verify       prove or refute every claim (as `dzsym verify`)
  weakest      the weakest-condition studies (as `dzsym verify --weakest`)
  generated    bundled laws: regenerate the C code into a temporary folder and diff
               with generated/; a law file: generate its C and compile it
  experiments  each paper's experiments on a short horizon (3 s and 2 s; bundled only)
  properties   the claimed closed-loop properties on a few random draws per law
  mutation     only with --mutate: the mutation score of each law (as `dzsym mutate`;
               minutes: every mutant of every law through every stage)
  deploy       only with --deploy: per law, the float32 controller's command error and
               verdicts, and the largest sample period keeping every property (with a
               zero-order hold, and with one sample of delay; docs/DEPLOY.md)

It writes DIR/report.html (self-contained: MathML formulas, embedded plots, works
offline), DIR/report.md with DIR/figures/*.png, and DIR/results.json.

examples:
  dzsym check                          every bundled law, report in ./{DEFAULT_OUT}/
  dzsym check my_law.py --out my-report   every stage for a law file of your own
  dzsym check --out build/report       the report elsewhere
  dzsym check --json > summary.json    a machine-readable summary on stdout
  dzsym check --skip weakest --draws 5 fewer studies, more random draws

exit codes: 0 everything passes, 1 something failed, 2 something is undecided
(unknown) and nothing failed, 64 bad usage."""

REPORT_EPILOG = f"""examples:
  dzsym report                          rebuild ./{DEFAULT_OUT}/ from its results.json
                                        (runs the checks first when there is none)
  dzsym report --from old/results.json --out old-report
  dzsym report --rerun                  run every check again, then write the report
  dzsym report --sweep w.sweep          the page of a sweep's store: DIR/sweep.html

exit codes: those of the results the report shows (0 pass, 1 failed, 2 unknown),
64 bad usage (a results file that cannot be read)."""


def register(commands) -> None:
    check = commands.add_parser(
        "check",
        help="the main job: verify every claim, check generated code, simulate, and write a report",
        description="For every bundled law (or the law NAME, or a law FILE): verify every claim, check the\n"
        "generated code, run the papers' experiments on a short horizon and the property checks on a few\n"
        "random draws, print a summary and write a self-contained HTML and Markdown report.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=CHECK_EPILOG,
    )
    check.add_argument("target", nargs="?", metavar="NAME|FILE", help="one law (default: every bundled law)")
    _common(check)
    check.add_argument("--skip", action="append", default=[], choices=SECTIONS, metavar="SECTION",
                       help="do not run this section (repeatable): " + ", ".join(SECTIONS))
    check.add_argument("--mutate", action="store_true",
                       help="also run the mutation section (as `dzsym mutate` for each law; minutes)")
    check.add_argument("--deploy", action="store_true",
                       help="also run the deploy section: float32, the largest sample period and the runtime "
                       "monitor of each law (docs/DEPLOY.md; a minute or more per law)")
    check.add_argument("--draws", type=int, default=2, metavar="N",
                       help="random draws per law for the property checks (default: %(default)s)")
    check.add_argument("--seed", type=int, default=0, help="hypothesis seed of the draws (default: %(default)s)")
    check.add_argument("--timeout", type=float, default=20.0, metavar="SECONDS",
                       help="seconds per z3 query (default: %(default)s)")
    check.add_argument("--certify", action="store_true",
                       help="re-decide every region z3 proved with cvc5 (as `dzsym verify --certify`)")
    check.add_argument("--certificates", metavar="DIR", default=None,
                       help="write a proof certificate for every proved claim into DIR and check it without any "
                       "solver; the report says how many regions each certifies (docs/CERTIFICATES.md; minutes)")
    check.add_argument("--generated", metavar="DIR", default=None,
                       help="the generated folder to compare with (default: the checkout's generated/ for "
                       "bundled laws; for a law file, its C is generated and compiled instead)")
    add_run_options(check)
    check.set_defaults(handler=run_check)

    report = commands.add_parser(
        "report",
        help="rebuild the report (HTML, Markdown) from a results.json of `dzsym check`",
        description="Write the HTML and Markdown report from the results of `dzsym check` (DIR/results.json)\n"
        "without rerunning anything, or with --rerun after running every check again.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=REPORT_EPILOG,
    )
    _common(report)
    report.add_argument("--from", dest="source", metavar="RESULTS",
                        help="the results file to render (default: DIR/results.json)")
    report.add_argument("--rerun", action="store_true", help="run every check again (as `dzsym check`) first")
    report.add_argument("--sweep", metavar="STORE", default=None,
                        help="instead: the page of a sweep's results store (dzsym sweep --store STORE) as DIR/sweep.html")
    report.set_defaults(handler=run_report, target=None, skip=[], draws=2, seed=0, timeout=20.0, generated=None,
                        mutate=False, deploy=False)


def _common(parser) -> None:
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help="the report folder (default: ./%(default)s)")
    parser.add_argument("--json", action="store_true",
                        help="print a machine-readable summary (statuses, verdicts, paths) as JSON on stdout")


class _PlainProgress:
    """One line per step on stderr (logs, CI, pipes)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def __call__(self, section, done, total, message):
        print(f"[{section} {done}/{total}] {message}", file=sys.stderr, flush=True)


class _RichProgress:
    """A live ``rich`` display on stderr: one bar per section."""

    def __init__(self):
        self.progress = Progress(SpinnerColumn(), TextColumn("[bold]{task.description:<12}"), BarColumn(),
                                 MofNCompleteColumn(), TimeElapsedColumn(), TextColumn("{task.fields[message]}"),
                                 console=Console(stderr=True))
        self.tasks = {}

    def __enter__(self):
        self.progress.start()
        return self

    def __exit__(self, *exc):
        self.progress.stop()
        return False

    def __call__(self, section, done, total, message):
        if section not in self.tasks:
            self.tasks[section] = self.progress.add_task(section, total=total, message=message)
        self.progress.update(self.tasks[section], total=total, completed=done, message=message)


def _progress():
    return _RichProgress() if sys.stderr.isatty() else _PlainProgress()


def _summary_rows(results):
    return [(name, section["status"], section_summary(name, section), f"{section.get('seconds', 0):.1f} s")
            for name, section in results["sections"].items()]


def _problems(results) -> list:
    """One line per row that is not ``pass`` (what fell short, and where)."""
    sections = results["sections"]
    lines = []
    for agreement in sections["verify"].get("agreement", []):
        if agreement["status"] != "pass":
            lines.append(agreement["text"])
    for row in sections["verify"].get("design", []):
        if row["status"] != "pass":
            lines.append(f"{row['case']}: hypothesis {row['text']}")
    for claim in sections["verify"].get("claims", []):
        if claim["status"] != "pass":
            lines.append(f"claim {claim['id']}: {claim['verdict']} (expected {claim['expected']})")
    for study in sections["weakest"].get("studies", []):
        if study["status"] != "pass":
            lines.append(f"weakest {study['study']}: {study['note']}")
    lines += [f"generated: {entry}" for entry in sections["generated"].get("stale", [])]
    if sections["generated"]["status"] == "unknown":
        lines.append(f"generated: {sections['generated'].get('note', '')}")
    for run in sections["experiments"].get("runs", []):
        if run["status"] != "pass":
            lines.append(f"experiment {run['name']}: {run.get('error', '')}")
    for law in sections["properties"].get("laws", []):
        for index, draw in enumerate(law["draws"], 1):
            if draw["status"] != "pass":
                bad = [str(k) for k, r in draw["results"].items() if not r["holds"]] or [draw.get("error", "")]
                lines.append(f"properties {law['name']} draw {index}: {', '.join(bad)}")
    return lines


def _print_summary(results, paths) -> None:
    rows = _summary_rows(results)
    colours = {"pass": "green", "FAIL": "bold red", "unknown": "yellow", "skipped": "dim"}
    table = Table(title=f"dzsym check: {results['status']} in {results['seconds']:.1f} s")
    for column, justify in (("section", "left"), ("status", "left"), ("result", "left"), ("time", "right")):
        table.add_column(column, justify=justify)
    for name, status, value, seconds in rows:
        table.add_row(name, f"[{colours[status]}]{status}[/]", value, seconds)
    Console().print(table)
    for line in _problems(results):
        print(f"  falls short: {line}")
    compiler = results.get("environment", {}).get("c_compiler", "")
    if compiler.startswith("none"):
        print(f"  note: C compiler: {compiler}")
    if paths:
        print(f"report: {paths['html']} (and {paths['markdown'].name}, {paths['json'].name})")


def _machine_summary(results, paths) -> dict:
    """``results`` without figures and formulas (the parts a machine reads), plus the report's paths."""

    def strip(value):
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if k not in ("figures", "formulas")}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    summary = strip(results)
    summary["report"] = {k: (str(v) if not isinstance(v, list) else [str(p) for p in v])
                         for k, v in (paths or {}).items() if k != "figures"}
    return summary


def _run_all(args) -> dict:
    count("--draws", args.draws, most=MAX_SEED, why="a draw's index is a 64-bit integer")
    seed("--seed", args.seed)
    positive("--timeout", args.timeout, most=MAX_QUERY_TIMEOUT, why=TIMEOUT_WHY)
    include = (("mutation",) if getattr(args, "mutate", False) else ()) + (("deploy",) if getattr(args, "deploy", False)
                                                                           else ())
    if not [n for n in SECTIONS if (n not in OPT_IN or n in include) and n not in args.skip]:
        raise ModelError("--skip names every section: nothing would run")
    loaded = load_cases(args.target)
    cases = [with_run_options(case, args, among=[c for c in loaded if c.loop is not None]) if case.loop is not None
             else case for case in loaded]
    bundled = args.target is None or args.target in bundled_names()
    # The papers' experiments run with every bundled law; a single law or a file has none.
    experiments = bundled_experiments() if args.target is None else ()
    # Bundled laws are compared with the committed generated/; a law file's C is generated and compiled.
    generated = args.generated if args.generated is not None else (bundled_generated_root() if bundled else None)
    out = prepare_out(args.out)  # before the work: an unwritable --out fails now, not after a minute
    finished = {}

    def keep(results):  # each finished section goes to results.json as the run goes
        finished["results"] = results
        write_partial_results(results, out)

    try:
        with _progress() as progress:
            return run_checks(cases, experiments=experiments, skip=tuple(args.skip), draws=args.draws,
                              seed=args.seed, settings=ProverSettings(query_timeout=args.timeout,
                                                                   certify=getattr(args, "certify", False)),
                              generated=generated, progress=progress, on_section=keep,
                              jobs=default_jobs(), include=include,
                              certificates=getattr(args, "certificates", None))
    except KeyboardInterrupt:
        if "results" in finished:
            write_report(finished["results"], out)
            done = [n for n, sec in finished["results"]["sections"].items()
                    if "interrupted" not in sec.get("note", "")]
            args.kept = (f"the finished sections ({', '.join(done)}) are in {out}/ "
                         f"(`dzsym report --out {out}` shows them)")
        raise


def _finish(args, results) -> int:
    paths = write_report(results, args.out)
    if args.json:
        print(json.dumps(_machine_summary(results, paths), indent=2))
    else:
        _print_summary(results, paths)
    return results["exit_code"]


def run_check(args) -> int:
    """Handler of ``dzsym check``: run every section, print the summary, write the report."""
    return _finish(args, _run_all(args))


def run_report(args) -> int:
    """Handler of ``dzsym report``: render ``--from`` (default ``DIR/results.json``), or rerun first."""
    if args.sweep is not None:
        return _sweep_page(args)
    source = Path(args.source) if args.source else Path(args.out) / "results.json"
    if args.rerun or (args.source is None and not source.exists()):
        if not args.rerun:
            print(f"dzsym report: no {source}; running the checks first", file=sys.stderr)
        results = _run_all(args)
    else:
        results = read_results(source)
    return _finish(args, results)


def _sweep_page(args) -> int:
    """``dzsym report --sweep STORE``: the sweep's page; exit 1 when a draw violated a property or blew up."""
    if args.rerun or args.source:
        raise ModelError(f"--sweep {args.sweep!r} renders a sweep's store: it takes neither --rerun nor --from")
    path, status = write_sweep_page(args.sweep, args.out)
    if args.json:
        print(json.dumps({"status": status, "report": {"html": str(path)}}, indent=2))
    else:
        print(f"sweep page: {path} ({status})")
    return status_exit_code(status)
