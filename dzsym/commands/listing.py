"""``dzsym list``: the bundled models and their design-condition checks."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(commands) -> None:
    parser = commands.add_parser(
        "list",
        help="bundled models and the results of their design-condition checks",
        description="List the bundled example plants and the results of their design-condition checks "
        "(robust gain, HJI, controllability and Lyapunov, observer dissipation, projection sets).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym list\n  dzsym list --json\n\nexit codes: 0 every check holds, 1 one is violated, "
        "2 one is undecided.\nThe LuGre example's Psi projection sets are violated under our reading of paper 000's\n"
        "lost values: a finding (docs/FINDINGS.md), so 'dzsym list' exits 1 on the bundled models.",
    )
    parser.add_argument("--json", action="store_true", help="print the checks as JSON")
    parser.set_defaults(handler=run)


def run(args) -> int:
    import json

    from dzsym.model.conditions import design_checks
    from dzsym.model.examples import bundled_examples

    examples = {name: design_checks(example) for name, example in bundled_examples().items()}
    statuses = {r.status for results in examples.values() for r in results}
    code = 1 if "violated" in statuses else (2 if "unknown" in statuses else 0)
    if getattr(args, "json", False):
        print(json.dumps({name: [{"name": r.name, "status": r.status, "statement": r.statement,
                                   "detail": r.detail, "values": r.values} for r in results]
                          for name, results in examples.items()}, indent=2, default=str))
        return code
    for example in bundled_examples().values():
        plant = example.plant
        print(f"{example.name}  ({type(plant).__name__}, n = {plant.order}; {example.source})")
        for result in examples[example.name]:
            print(f"  [{result.status:>8}] {result.name}: {result.statement}")
            if result.detail:
                print(f"             {result.detail}")
        print()
    return code
