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
        epilog="example:\n  dzsym list",
    )
    parser.set_defaults(handler=run)


def run(args) -> int:
    from dzsym.model.conditions import design_checks
    from dzsym.model.examples import bundled_examples

    for example in bundled_examples().values():
        plant = example.plant
        print(f"{example.name}  ({type(plant).__name__}, n = {plant.order}; {example.source})")
        for result in design_checks(example):
            print(f"  [{result.status:>8}] {result.name}: {result.statement}")
            if result.detail:
                print(f"             {result.detail}")
        print()
    return 0
