from __future__ import annotations

import json

from dzsym.cli import main


def test_list_reports_the_projection_finding(capsys):
    code = main(["list", "--json"])
    checks = json.loads(capsys.readouterr().out)
    for name in ("jasim_t1", "jasim_t2"):
        statuses = {c["name"]: c["status"] for c in checks[name]}
        assert statuses["projection Psi_1"] == "violated" and statuses["observer dissipation"] == "holds"
    for name in ("wang2004", "sato2005"):
        assert checks[name] and all(c["status"] == "holds" for c in checks[name])
    assert code == 1  # a violated design condition is a failing exit, finding or not


def test_bad_option_is_usage_not_unknown(capsys):
    assert main(["list", "--no-such-option"]) == 64
