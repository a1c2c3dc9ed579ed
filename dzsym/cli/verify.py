"""``dzsym verify``: decide every claim of a law (bundled or a file), or one claim."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from dzsym.cli.options import TIMEOUT_WHY, default_jobs, jobs, positive
from dzsym.errors import DerivationError
from dzsym.load import bundled_names, is_law_file, law_name, load_cases
from dzsym.prove.certificates import certify, summary_line
from dzsym.prove.check import MAX_QUERY_TIMEOUT, ProverSettings
from dzsym.prove.record import latex_escape, record_latex, record_markdown, record_text, verdict_dict
from dzsym.prove.suite import claims_of, select_claims, summary_exit_code, verify
from dzsym.prove.weakest import run_weakest_studies

__all__ = ["register", "run"]

EPILOG = """examples:
  dzsym verify                     every bundled claim (W1, S1, T1, T2 and the findings)
  dzsym verify T1                  one claim by id (or a derivation name) among the bundled
  dzsym verify my_law.py --json    a law file of your own, as JSON
  dzsym verify my_law.py --claim MY1   one claim of a file
  dzsym verify wang2004 --weakest  also the weakest k* under which W1 holds
  dzsym verify S1-eq21 --format latex   a record for a paper's appendix
  dzsym verify --certify           every bundled claim, z3's proofs re-decided by cvc5
  dzsym verify wang2004 --certificates certs   a proof certificate per proved claim, checked
                                   (dzsym certificate check certs checks them again, alone)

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
    parser.add_argument("target", nargs="?", metavar="NAME|FILE|CLAIM",
                        help="a bundled law, a law file, or a claim id / derivation name among the bundled")
    parser.add_argument("--claim", metavar="ID", help="decide only this claim (or derivation) of the target")
    parser.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    parser.add_argument("--format", choices=("summary", "text", "markdown", "latex"), default="summary",
                        help="summary table (default) or a full record per claim")
    parser.add_argument("--weakest", action="store_true",
                        help="also run the law's weakest-condition studies")
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds per z3 query (default 20)")
    parser.add_argument("--jobs", type=int, default=default_jobs(), metavar="N",
                        help="decide the claims, region by region, in N processes (default: one per core)")
    parser.add_argument("--certify", action="store_true",
                        help="re-decide every region z3 proved with cvc5, the second solver (a disagreement "
                        "makes the verdict unknown)")
    parser.add_argument("--certificates", metavar="DIR",
                        help="write a proof certificate for every proved claim into DIR and check it without any "
                        "solver (docs/CERTIFICATES.md); the report says how many regions each certifies")
    parser.add_argument("--as-written", action="store_true",
                        help="decide each claim in the variables it is written in: no search for a change of "
                        "variables (a derivation's declared coordinates are still used)")
    parser.set_defaults(handler=run)


def _print_weakest(row, *, stream):
    weakest = "n/a" if row["weakest"] is None else f"{row['weakest']:.4g}"
    below = "n/a" if row["refuted_below"] is None else f"{row['refuted_below']:.4g}"
    ratio = row["paper_over_weakest"]
    comparison = f"the paper's condition is {ratio:.3g}x the weakest" if ratio else \
        "the weakest value is <= 0: every k* above it works"
    print(f"  {row['study']}: proved for {row['parameter']} >= {weakest}, refuted at {below}; "
          f"paper requires {row['paper_condition']:.4g}; {comparison} {row['note']}", file=stream)


def _targets(target):
    """The cases and the claim selector a ``verify`` target means.

    In order: every bundled law (no target), a ``.py`` file, a bundled law's name, a claim id or
    derivation name among the bundled laws, then any other existing path (so a file in the working
    directory named like a claim does not shadow the claim).
    """
    if target is None or target.endswith(".py") or target in bundled_names():
        return load_cases(target), None
    bundled = load_cases(None)
    if any(target in (d.name, c.id) for d, c in claims_of(bundled)) or not is_law_file(target):
        return bundled, target
    return load_cases(target), None


def _certificate_text(certificates, verdict, form) -> str:
    summary = certificates.get((verdict.derivation, verdict.claim_id))
    if summary is None:
        return ""
    line = f"certificate: {summary_line(summary)}"
    return {"text": f"\n  {line}", "markdown": f"\n- {line}\n", "latex": f"\n{latex_escape(line)}"}[form]


def run(args) -> int:
    jobs("--jobs", args.jobs)
    settings = ProverSettings(query_timeout=positive("--timeout", args.timeout, most=MAX_QUERY_TIMEOUT,
                                                     why=TIMEOUT_WHY), certify=args.certify,
                              coordinates=not args.as_written)
    if args.certificates and Path(args.certificates).exists() and not Path(args.certificates).is_dir():
        raise DerivationError(f"--certificates {args.certificates!r} is a file, not a folder")
    cases, selector = _targets(args.target)
    if not any(case.claims for case in cases):
        raise DerivationError(f"{args.target} declares no claims: give a Derivation claims=(Claim(...), ...)")
    pairs = select_claims(cases, args.claim or selector)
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
    verdicts = verify(pairs, settings=settings, progress=progress, jobs=args.jobs)
    certificates = {}
    if args.certificates:
        laws = {d.name: law_name(case) for case in cases for d in case.derivations}
        certificates = certify(pairs, verdicts, args.certificates, law_of=lambda d: laws[d.name],
                               jobs=args.jobs)
    total = time.perf_counter() - started
    weakest = []
    if args.weakest:
        studies = [study for case in cases for study in case.studies]
        if not studies:
            print(f"weakest conditions: {', '.join(c.name for c in cases)} declares no weakest-condition "
                  "studies (Case(studies=...))", file=progress_stream)
        else:
            print("weakest conditions:", file=progress_stream)
            weakest = run_weakest_studies(studies, settings,
                                          progress=lambda row: _print_weakest(row, stream=progress_stream))
    if args.json:
        rows = [dict(verdict_dict(v), certificate=certificates.get((v.derivation, v.claim_id))) for v in verdicts]
        print(json.dumps({"claims": rows, "seconds": round(total, 3),
                          "weakest": weakest}, indent=2))
    elif args.format == "summary":
        for verdict in verdicts:
            if verdict.counterexample:
                point = ", ".join(f"{k}={v}" for k, v in verdict.counterexample.items())
                print(f"  {verdict.claim_id}: counterexample (confirmed, V'-W = {verdict.residual_value}): {point}")
            if verdict.note:
                print(f"  {verdict.claim_id}: {verdict.note}")
            if (verdict.derivation, verdict.claim_id) in certificates:
                summary = certificates[verdict.derivation, verdict.claim_id]
                print(f"  {verdict.claim_id}: {summary_line(summary)}")
                for leaf in summary["uncertified"]:
                    print(f"    {leaf['kind']} on '{leaf['conditions']}': {leaf['reason']}")
        passed = sum(v.passed for v in verdicts)
        print(f"{passed} passed, {len(verdicts) - passed} failed or unknown, of {len(verdicts)} claims "
              f"in {total:.1f} s")
    else:
        render = {"text": lambda v: record_text(v, full=True), "markdown": record_markdown,
                  "latex": record_latex}[args.format]
        print("\n\n".join(render(v) + _certificate_text(certificates, v, args.format) for v in verdicts))
    return summary_exit_code(verdicts)
