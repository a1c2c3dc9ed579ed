"""Paths read from files are input (issue 22): a manifest of ``dzsym generate --output DIR`` never makes
dzsym remove a file outside DIR (the report folder's list: tests/report/test_report_paths.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dzsym.cli import main
from dzsym.errors import UnsafePathError
from dzsym.files import inside

TOUR_LAW = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")


def test_inside_keeps_a_plain_name_and_refuses_every_way_out(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    (tmp_path / "elsewhere").mkdir()
    (folder / "link").symlink_to(tmp_path / "elsewhere")
    (folder / "file-link").symlink_to(tmp_path / "precious.txt")
    assert inside(folder, "a.c", source="test") == folder / "a.c"
    assert inside(folder, "figures/f.png", source="test") == folder / "figures" / "f.png"
    for name in ("../precious.txt", "figures/../../precious.txt", str(tmp_path / "precious.txt"), "link/x",
                 "file-link", "", "a\0b", None, 3):
        with pytest.raises(UnsafePathError, match="refused"):
            inside(folder, name, source="test")


def _bad_manifest(folder: Path, name: str) -> None:
    manifest = folder / "first_order" / "manifest.json"
    data = json.loads(manifest.read_text())
    data["files"][name] = "0" * 64
    manifest.write_text(json.dumps(data))


@pytest.mark.parametrize("entry", ["../../precious.txt", "PRECIOUS", "escape/precious.txt"])
def test_generate_refuses_a_manifest_that_names_a_file_outside_its_folder(tmp_path, capsys, entry):
    out = tmp_path / "build"
    precious = tmp_path / "precious.txt"
    precious.write_text("mine\n")
    assert main(["generate", "--output", str(out), TOUR_LAW]) == 0
    entry = entry.replace("PRECIOUS", str(precious))
    if entry.startswith("escape/"):
        (out / "first_order" / "escape").symlink_to(tmp_path)
    _bad_manifest(out, entry)
    before = sorted(p.name for p in (out / "first_order").iterdir())
    capsys.readouterr()
    assert main(["generate", "--output", str(out), TOUR_LAW]) == 64
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "manifest.json" in err and "refused" in err
    assert precious.read_text() == "mine\n"
    assert sorted(p.name for p in (out / "first_order").iterdir()) == before  # nothing moved or removed
