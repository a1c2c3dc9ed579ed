"""``dzsym certificate check DIR``: re-check the certificates ``dzsym verify --certificates DIR`` wrote."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from dzsym.errors import DerivationError
from dzsym.load import load_cases
from dzsym.prove.certificate_check import check_directory
from dzsym.prove.certificates import certificate_summary
from dzsym.status import EXIT_FAILED, EXIT_OK, EXIT_UNKNOWN

__all__ = ["register", "run"]

EPILOG = """examples:
  dzsym verify wang2004 --certificates certs   write them (one JSON file per proved claim)
  dzsym certificate check certs                check them: exact arithmetic only, no solver
  dzsym certificate check certs --law my_law.py   the law from this file, whatever they name

exit codes: 0 every certificate checks and covers every region, 1 a certificate is
rejected, 2 none is rejected but some regions rest on a solver's word, 64 bad input
(a folder without certificates, a file that is not one)."""


def register(commands) -> None:
    parser = commands.add_parser(
        "certificate", help="check proof certificates without any solver",
        description="Check the proof certificates in DIR against the law they name: V' is derived again\n"
        "from the law, each region rebuilt, and each certificate checked in exact rational arithmetic\n"
        "(docs/CERTIFICATES.md).", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG)
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    check = actions.add_parser("check", help="check every certificate of a folder",
                               formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG)
    check.add_argument("directory", metavar="DIR", help="a folder of certificates (*.json)")
    check.add_argument("--law", metavar="NAME|FILE", help="load the law from here instead of where each certificate "
                       "says it is")
    check.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.set_defaults(handler=run)


def run(args) -> int:
    directory = Path(args.directory)
    if not directory.is_dir() or not any(directory.glob("*.json")):
        raise DerivationError(f"certificate check {str(directory)!r}: not a folder of certificates (*.json)")
    cache: dict = {}

    def derivations_for(law):
        key = args.law or law
        if not isinstance(key, str):
            raise DerivationError(f"a certificate in {str(directory)!r} names no law (law={law!r}); give --law")
        if key not in cache:
            cache[key] = [d for case in load_cases(key) for d in case.derivations]
        return cache[key]

    results = check_directory(directory, derivations_for)
    rows = [certificate_summary(result, path) for path, result in results]
    if args.json:
        print(json.dumps({"certificates": rows}, indent=2))
    else:
        for row in rows:
            verdict = "accepted" if row["accepted"] else "REJECTED"
            print(f"  {row['claim']:<24} {row['derivation']:<24} {verdict:<9} {row['certified']}/{row['regions']} "
                  f"regions certified, {row['solver_word']} on a solver's word")
            if row["reason"]:
                print(f"    rejected: {row['reason']}")
            for leaf in row["uncertified"]:
                if leaf["kind"] == "solver":
                    print(f"    solver's word on '{leaf['conditions']}': {leaf['reason']}")
        total = sum(r["regions"] for r in rows)
        print(f"{sum(r['accepted'] for r in rows)} of {len(rows)} certificates accepted; "
              f"{sum(r['certified'] for r in rows)} of {total} regions certified")
    if not all(r["accepted"] for r in rows):
        return EXIT_FAILED
    return EXIT_UNKNOWN if any(r["solver_word"] for r in rows) else EXIT_OK
