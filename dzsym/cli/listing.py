"""``dzsym list``: the laws (bundled, or a file's) and the results of their design-condition checks."""

from __future__ import annotations

import argparse
import json

from dzsym.derive.declare import describe
from dzsym.load import load_cases
from dzsym.status import EXIT_FAILED, EXIT_OK, EXIT_UNKNOWN

__all__ = ["register", "run"]


def register(commands) -> None:
    parser = commands.add_parser(
        "list",
        help="the laws and the results of their design-condition checks",
        description="List the bundled laws (or a law file's) with their plants and the results of their "
        "design-condition checks at their design values (robust gain, HJI, controllability and Lyapunov, "
        "observer dissipation, projection sets).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym list\n  dzsym list --json\n  dzsym list my_law.py\n\n"
        "exit codes: 0 every check holds, 1 one is violated, 2 one is undecided.\n"
        "The LuGre laws' Psi projection sets are violated under our reading of paper 000's\n"
        "lost values: a finding (docs/FINDINGS.md), so 'dzsym list' exits 1 on the bundled laws.",
    )
    parser.add_argument("target", nargs="?", metavar="NAME|FILE", help="one law (default: every bundled law)")
    parser.add_argument("--json", action="store_true", help="print the checks as JSON")
    parser.set_defaults(handler=run)


def run(args) -> int:
    cases = load_cases(args.target)
    checks = {case.name: (case.design_conditions() if case.design_conditions else []) for case in cases}
    statuses = {r.status for results in checks.values() for r in results}
    code = EXIT_FAILED if "violated" in statuses else (EXIT_UNKNOWN if "unknown" in statuses else EXIT_OK)
    if args.json:
        print(json.dumps({name: [{"name": r.name, "status": r.status, "statement": r.statement,
                                   "detail": r.detail, "values": r.values} for r in results]
                          for name, results in checks.items()}, indent=2, default=str))
        return code
    for case in cases:
        print(f"{case.name}: {case.title} ({case.source})")
        if case.loop is not None:
            print(f"  closed loop: {len(case.loop.states)} states, {len(case.loop.parameters)} parameters; "
                  f"claims: {', '.join(c.id for _, c in case.claims)}")
        rows = describe(case)
        if rows:
            print(f"  declared at {case.declaration.where}; given: {', '.join(case.declaration.given)}")
            for name, value, note in rows:
                print(f"  {name} ({note}):")
                print(f"      {value}")
        if not checks[case.name]:
            print("  (no design-condition checks declared)")
        for result in checks[case.name]:
            print(f"  [{result.status:>8}] {result.name}: {result.statement}")
            if result.detail:
                print(f"             {result.detail}")
        print()
    return code
