"""The command line starts without the libraries only some commands need (matplotlib, scipy).

A command builds its own parser alone (:data:`dzsym.cli.COMMAND_MODULES`), but ``dzsym --help`` imports
every command module, and a heavy import at the top of a module many commands reach is paid by all of
them; those few are imported where they are used.
"""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("matplotlib", "scipy")


def test_the_command_line_imports_no_plotting_or_scipy():
    code = f"import sys, dzsym.cli; print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]", result.stdout


#: What `dzsym simulate` never uses: the solvers' second opinion, hypothesis, the sweep's store and cluster,
#: the report's tables, python-control, plotting (imported by --plot itself) and scipy.
NOT_FOR_SIMULATE = ("cvc5", "hypothesis", "dask", "distributed", "pyarrow", "rich", "control", "matplotlib", "scipy")


def test_a_command_imports_its_own_module_only():
    """``dzsym simulate`` builds its own parser alone, so its start-up does not pay for the other commands'
    libraries; ``dzsym --help`` (and an unknown command) still lists every command."""
    code = ("import sys, dzsym.cli as cli; cli.build_parser('simulate'); "
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({NOT_FOR_SIMULATE!r}))); "
            "print(sorted(m for m in sys.modules if m.startswith('dzsym.cli.')))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    heavy, modules = result.stdout.strip().splitlines()
    assert heavy == "[]", heavy
    assert "dzsym.cli.verify" not in modules and "dzsym.cli.simulate" in modules, modules


def test_help_lists_every_command(capsys):
    from dzsym.cli import COMMAND_MODULES, main

    assert main(["--help"]) == 0
    listed = capsys.readouterr().out
    assert all(f"    {name}" in listed for name in COMMAND_MODULES)
    assert main(["simulat", "wang2004"]) == 64  # a typo is told the choices, every command among them
    told = capsys.readouterr().err
    assert "choose from" in told and all(f"'{name}'" in told for name in COMMAND_MODULES), told


def test_loading_theorem_2_does_not_declare_theorem_1():
    """jasim_t2 imports jasim_t1 for its plant, update laws and claim; theorem 1's own case is declared on
    first use (derivations/jasim_t1.py's module __getattr__), and then is the one the loader returns."""
    code = ("import sys; from dzsym.load import load_case; load_case('jasim_t2'); "
            "t1 = sys.modules['dzsym.bundled.jasim_t1']; print('CASE' in vars(t1)); "
            "print(t1.CASE is t1.CASE, load_case('jasim_t1').name)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["False", "True", "jasim_t1"], result.stdout
