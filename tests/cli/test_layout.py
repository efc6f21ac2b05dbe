"""`steakhouse layout check` and `layout list`, through the real entry point."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from steakhouse.cli.main import main

DATA = Path(__file__).resolve().parents[1] / "domain" / "data"
REPO = Path(__file__).resolve().parents[2]
GOOD = '''name = "{name}"
grid = """
XMOPBWDSX
X1     2X
XXXXXXXXX
"""
'''


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["layout", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_check_all_repository_layouts_ok(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "check", str(REPO / "layouts"), str(DATA / "10x15_steak.layout"))
    assert code == 0, err
    assert err == ""
    assert "practice.toml: ok: layout 'practice'" in out
    assert "10x15_steak.layout: ok: layout '10x15_steak' (imported)" in out
    assert len(out.splitlines()) == len(list((REPO / "layouts").glob("*.toml"))) + 1


def test_check_reports_each_problem_with_file_row_and_column(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('grid = """\nXMOPBWDSX\nX1  Q  2X\nXXXXXXXX\n"""\n')
    good = tmp_path / "good.toml"
    good.write_text(GOOD.format(name="good"))
    code, out, err = run(capsys, "check", str(bad), str(good))
    assert code == 1
    assert err.splitlines() == [
        f"{bad}:row 2:col 5: unknown character 'Q'",
        f"{bad}:row 3: ragged row: 8 characters, the first row has 9",
    ]
    assert out.splitlines() == [f"{good}: ok: layout 'good' (custom), 9x3, 4 orders"]


def test_check_refuses_code_in_a_layout_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    marker = tmp_path / "pwned"
    evil = tmp_path / "evil.layout"
    evil.write_text(f"__import__('os').system('touch {marker}')")
    code, _, err = run(capsys, "check", str(evil))
    assert code == 1
    assert err.startswith(f"{evil}: not a Python dict literal")
    assert not marker.exists()


def test_check_duplicate_names_missing_files_and_other_suffixes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "a.toml").write_text(GOOD.format(name="same"))
    (tmp_path / "b.toml").write_text(GOOD.format(name="same"))
    notes = tmp_path / "notes.txt"
    notes.write_text("hello")
    code, out, err = run(capsys, "check", str(tmp_path), str(tmp_path / "gone.toml"), str(notes))
    assert code == 1
    lines = err.splitlines()
    assert f"{tmp_path / 'b.toml'}: duplicate layout name 'same' (also in {tmp_path / 'a.toml'})" in lines
    assert any(line.startswith(f"{tmp_path / 'gone.toml'}: cannot read file") for line in lines)
    assert f"{notes}: not a layout file (expected .toml or .layout)" in lines
    assert out.splitlines() == [f"{tmp_path / 'a.toml'}: ok: layout 'same' (custom), 9x3, 4 orders"]


def test_check_an_empty_folder_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "check", str(tmp_path))
    assert code == 1 and "no layout files found" in err


def test_list_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "list", "--json")
    assert code == 0
    names = {d["name"]: d for d in json.loads(out)}
    assert names["practice"]["orders"] == 2 and names["island_1"]["sim_set"] is True


def test_installed_console_script_exit_codes(tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("steakhouse")
    ok = subprocess.run(
        [str(exe), "layout", "check", str(REPO / "layouts" / "practice.toml")], capture_output=True, text=True
    )
    assert ok.returncode == 0, ok.stderr
    bad = tmp_path / "x.toml"
    bad.write_text('grid = """\nXX\n"""\n')
    failed = subprocess.run([str(exe), "layout", "check", str(bad)], capture_output=True, text=True)
    assert failed.returncode == 1
    assert "missing human start '1'" in failed.stderr and "Traceback" not in failed.stderr
