"""``dzsym generate``: write (or ``--check``) the committed C of the bundled derivations."""

from __future__ import annotations

import argparse
import sys

__all__ = ["register", "run"]


def register(commands) -> None:
    parser = commands.add_parser(
        "generate",
        help="write generated/ (C, headers, serialized CasADi Functions, manifests); --check diffs it",
        description="Generate the C code, headers, serialized CasADi Functions and manifests of the\n"
        "bundled derivations into generated/<derivation>/. With --check, regenerate into a temporary\n"
        "folder and compare with generated/ instead (exit 1, naming the stale files, when they differ).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym generate\n  dzsym generate --check\n  dzsym generate --output build/gen wang2004",
    )
    parser.add_argument("derivations", nargs="*", metavar="DERIVATION",
                        help="bundled derivations to generate (default: all of derivations.BUNDLED)")
    parser.add_argument("--output", default=None, metavar="DIR",
                        help="the generated folder (default: generated/ of the checkout that holds derivations/)")
    parser.add_argument("--check", action="store_true",
                        help="do not write: regenerate into a temporary folder and diff against DIR")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from derivations import BUNDLED
    from dzsym.codegen.emit import check, generate
    from dzsym.errors import CodegenError

    from dzsym.codegen.emit import default_root

    args.output = str(default_root()) if args.output is None else args.output
    unknown = [name for name in args.derivations if name not in BUNDLED]
    if unknown:
        raise CodegenError(f"unknown derivation(s) {unknown}; bundled: {list(BUNDLED)}")
    names = tuple(args.derivations) or BUNDLED
    if args.check:
        stale = check(args.output, names)
        if stale:
            print(f"{args.output} is stale; run `dzsym generate` to refresh it:", file=sys.stderr)
            for entry in stale:
                print(f"  {entry}", file=sys.stderr)
            return 1
        print(f"{args.output} is up to date ({len(names)} derivations)")
        return 0
    written = generate(args.output, names)
    total = sum(path.stat().st_size for path in written)
    print(f"wrote {len(written)} files ({total / 1024:.0f} KiB) to {args.output}/ for {', '.join(names)}")
    return 0
