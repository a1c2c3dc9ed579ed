"""``dzsym verify``: decide every bundled claim, a module's, a file's, or one claim."""

from __future__ import annotations

import argparse
import sys
import time

__all__ = ["register", "run"]

EPILOG = """examples:
  dzsym verify                     every bundled claim (W1, S1, T1, T2 and the findings)
  dzsym verify T1                  one claim by id (or a derivation or module name)
  dzsym verify my_law.py --json    a derivation module of your own, as JSON
  dzsym verify wang2004 --weakest  also the weakest k* under which W1 holds
  dzsym verify S1-eq21 --format latex   a record for a paper's appendix

exit codes: 0 every claim passes (expected refutations refuted with a confirmed
counterexample), 1 a claim is refuted (or an expected refutation is proved), 2 some
are unknown and none fails, 64 bad input."""


def register(commands) -> None:
    parser = commands.add_parser(
        "verify",
        help="prove or refute the claimed inequalities on V'",
        description="Compute V' along each closed loop and prove, or refute with a re-checked\n"
        "counterexample, each claimed inequality under its hypotheses.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
    )
    parser.add_argument("target", nargs="?", help="bundled module, derivation, claim id, or path/to/file.py")
    parser.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    parser.add_argument("--format", choices=("summary", "text", "markdown", "latex"), default="summary",
                        help="summary table (default) or a full record per claim")
    parser.add_argument("--weakest", action="store_true", help="also find the weakest design conditions")
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds per z3 query (default 20)")
    parser.set_defaults(handler=run)


def _print_weakest(row, *, stream):
    weakest = "n/a" if row["weakest"] is None else f"{row['weakest']:.4g}"
    below = "n/a" if row["refuted_below"] is None else f"{row['refuted_below']:.4g}"
    ratio = row["paper_over_weakest"]
    comparison = f"the paper's condition is {ratio:.3g}x the weakest" if ratio else \
        "the weakest value is <= 0: every k* above it works"
    print(f"  {row['study']}: proved for {row['parameter']} >= {weakest}, refuted at {below}; "
          f"paper requires {row['paper_condition']:.4g}; {comparison} {row['note']}", file=stream)


def run(args) -> int:
    import json

    from dzsym.prove.check import ProverSettings
    from dzsym.prove.suite import select, summary_exit_code, verify
    from dzsym.report.record import record_latex, record_markdown, record_text, verdict_dict

    settings = ProverSettings(query_timeout=args.timeout)
    pairs = select(args.target)
    started = time.perf_counter()
    progress_stream = sys.stderr if args.json else sys.stdout

    def progress(verdict):
        if args.format == "summary":
            print(f"  {verdict.claim_id:<28} {verdict.derivation:<28} {verdict.verdict:<8} "
                  f"expected {verdict.expected:<8} {verdict.status:<8} {verdict.seconds:6.2f} s  {verdict.method}",
                  file=progress_stream)

    if args.format == "summary":
        print(f"  {'claim':<28} {'derivation':<28} {'verdict':<8} {'':<17} {'status':<8} {'time':>8}",
              file=progress_stream)
    verdicts = verify(pairs, settings=settings, progress=progress)
    total = time.perf_counter() - started
    weakest = []
    if args.weakest:
        from derivations import BUNDLED
        from dzsym.prove.weakest import bundled_weakest_studies, run_weakest_studies

        module = args.target if args.target in BUNDLED else None
        print("weakest conditions:", file=progress_stream)
        weakest = run_weakest_studies(bundled_weakest_studies(module), settings,
                                      progress=lambda row: _print_weakest(row, stream=progress_stream))
    if args.json:
        print(json.dumps({"claims": [verdict_dict(v) for v in verdicts], "seconds": round(total, 3),
                          "weakest": weakest}, indent=2))
    elif args.format == "summary":
        for verdict in verdicts:
            if verdict.counterexample:
                point = ", ".join(f"{k}={v}" for k, v in verdict.counterexample.items())
                print(f"  {verdict.claim_id}: counterexample (confirmed, V'-W = {verdict.residual_value}): {point}")
            if verdict.note:
                print(f"  {verdict.claim_id}: {verdict.note}")
        passed = sum(v.passed for v in verdicts)
        print(f"{passed} passed, {len(verdicts) - passed} failed or unknown, of {len(verdicts)} claims "
              f"in {total:.1f} s")
    else:
        render = {"text": lambda v: record_text(v, full=True), "markdown": record_markdown,
                  "latex": record_latex}[args.format]
        print("\n\n".join(render(v) for v in verdicts))
    return summary_exit_code(verdicts)
