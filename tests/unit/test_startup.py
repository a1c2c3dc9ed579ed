"""The command line starts without the libraries only some commands need (matplotlib, scipy).

Every command module is imported to build the parser, so a heavy import at the top of any module
the commands reach is paid by ``dzsym verify`` too; those few are imported where they are used.
"""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("matplotlib", "scipy")


def test_the_command_line_imports_no_plotting_or_scipy():
    code = f"import sys, dzsym.cli; print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]", result.stdout
