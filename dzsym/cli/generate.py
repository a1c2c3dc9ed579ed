"""``dzsym generate``: write (or ``--check``) the C, headers, serialized Functions and manifests of laws."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dzsym.cli.options import output_folder
from dzsym.codegen.config import PRECISIONS, precision_config
from dzsym.codegen.emit import check, generate
from dzsym.codegen.fmu import write_fmu
from dzsym.errors import CodegenError
from dzsym.load import bundled_generated_root, is_law_file, load_cases
from dzsym.status import EXIT_FAILED, EXIT_OK

__all__ = ["register", "run"]


def register(commands) -> None:
    parser = commands.add_parser(
        "generate",
        help="write generated code (C, headers, serialized CasADi Functions, manifests); --check diffs it",
        description="Generate the C code, headers, serialized CasADi Functions and manifests of laws into\n"
        "DIR/<law>/: the bundled laws into the checkout's generated/, a law file's next to it in\n"
        "generated/ unless --output says where. With --check, regenerate into a temporary folder and\n"
        "compare with DIR instead (exit 1, naming the stale files, when they differ).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  dzsym generate\n  dzsym generate --check\n  dzsym generate --output build/gen wang2004\n"
        "  dzsym generate --output build/gen my_law.py\n"
        "  dzsym generate --precision single --output build/gen wang2004\n"
        "  dzsym generate --fmu build/fmu wang2004\n\n"
        "exit codes: 0 written (or up to date), 1 stale (--check), 64 bad input.",
    )
    parser.add_argument("targets", nargs="*", metavar="NAME|FILE",
                        help="bundled laws or law files to generate (default: every bundled law)")
    parser.add_argument("--output", default=None, metavar="DIR",
                        help="the generated folder (default: generated/ of the checkout for bundled laws, "
                        "generated/ beside a law file)")
    parser.add_argument("--check", action="store_true",
                        help="do not write: regenerate into a temporary folder and diff against DIR")
    parser.add_argument("--precision", choices=tuple(PRECISIONS), default="double",
                        help="the C type of casadi_real: double (default, DIR/<law>/) or single, float32 C for "
                        "targets that compute in float, written beside it in DIR/<law>-float32/")
    parser.add_argument("--fmu", default=None, metavar="DIR",
                        help="write an FMI 2.0 co-simulation FMU of each law's controller to DIR/<law>_fmu.fmu instead "
                        "(inputs: the measured states; outputs: the command and the controller's states; parameters: "
                        "the design values), built from its generated C with this machine's C compiler (docs/DEPLOY.md)")
    parser.set_defaults(handler=run)


def _output(args) -> Path:
    if args.output is not None:
        return Path(args.output)
    files = {Path(t).resolve().parent for t in args.targets if is_law_file(t)}
    if not files:
        return bundled_generated_root()
    if len(files) > 1 or not all(is_law_file(t) for t in args.targets):
        raise CodegenError("targets mix bundled laws and law files, or files from several folders: "
                           "say where the code goes with --output DIR")
    return files.pop() / "generated"


def run(args) -> int:
    cases = [case for target in (args.targets or [None]) for case in load_cases(target)]
    for case in cases:
        case.require_loop("generated")
    if args.fmu is not None:
        if args.check or args.output is not None:
            raise CodegenError("--fmu DIR writes only the FMUs: it takes neither --check nor --output")
        output_folder("--fmu", Path(args.fmu))
        config = precision_config(args.precision)
        for case in cases:
            path = write_fmu(case, args.fmu, config=config)
            print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB): the FMI 2.0 co-simulation FMU of {case.name}'s "
                  "controller")
        return EXIT_OK
    output = _output(args)
    if not args.check:
        output_folder("--output", output)  # before the code is built: a bad folder fails now, in one line
    names = ", ".join(case.name for case in cases)
    config = precision_config(args.precision)
    if args.check:
        stale = check(cases, output, config=config)
        if stale:
            print(f"{output} is stale; run `dzsym generate` to refresh it:", file=sys.stderr)
            for entry in stale:
                print(f"  {entry}", file=sys.stderr)
            return EXIT_FAILED
        print(f"{output} is up to date ({len(cases)} laws: {names})")
        return EXIT_OK
    written = generate(cases, output, config=config)
    total = sum(path.stat().st_size for path in written)
    print(f"wrote {len(written)} files ({total / 1024:.0f} KiB) to {output}/ for {names}")
    return EXIT_OK
