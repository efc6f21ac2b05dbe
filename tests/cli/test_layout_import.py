"""`steakhouse layout import FILE.layout [--out DIR] [--map-soup]`: an Overcooked-AI layout to
TOML, saying what it mapped or refused; `.layout` files in a layouts folder are listed and named."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from steakhouse.cli.main import main
from steakhouse.domain.layout import available_layouts, load_layout

DATA = Path(__file__).resolve().parents[1] / "domain" / "data"
# Overcooked-AI's cramped_room: a soup kitchen (pot, onions, dishes; no meat, sink or board).
CRAMPED_ROOM = '''{
    "grid":  """XXPXX
                O  2O
                X1  X
                XDXSX""",
    "start_order_list": None,
    "cook_time": 20,
    "num_items_for_soup": 3,
    "delivery_reward": 20,
    "rew_shaping_params": None
}
'''


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["layout", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def soup(tmp_path: Path) -> Path:
    path = tmp_path / "cramped_room.layout"
    path.write_text(CRAMPED_ROOM, encoding="utf-8")
    return path


def test_steak_layout_imports_to_a_valid_toml(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "import", str(DATA / "10x15_steak.layout"), "--out", str(tmp_path))
    assert code == 0, err
    target = tmp_path / "10x15_steak.toml"
    assert out.strip() == str(target)
    assert "ignored (no Steakhouse counterpart): delivery_reward, num_items_for_steak, rew_shaping_params" in err
    original, converted = load_layout(DATA / "10x15_steak.layout"), load_layout(target)
    assert converted.grid == original.grid
    assert (converted.human_start, converted.robot_start, converted.cook_time) == (
        original.human_start,
        original.robot_start,
        original.cook_time,
    )


def test_soup_kitchen_is_refused_with_the_reason(
    soup: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, "import", str(soup), "--out", str(tmp_path / "out"))
    assert code == 1
    assert "soup kitchen (no meat dispenser, sink, chopping board)" in err
    assert "--map-soup" in err
    assert not (tmp_path / "out").exists()


def test_soup_kitchen_maps_behind_the_flag(soup: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "import", str(soup), "--map-soup", "--out", str(tmp_path))
    assert code == 0, err
    assert "mapped: row 1 col 3: pot -> grill ('P')" in err
    assert "mapped: row 2 col 5: onion dispenser -> meat dispenser ('M')" in err
    assert "mapped: row 1 col 2: counter -> chopping board ('B')" in err
    assert "mapped: row 1 col 4: counter -> sink ('W')" in err
    layout = load_layout(tmp_path / "cramped_room.toml")
    assert layout.grid == ("XBPWX", "O   M", "X   X", "XDXSX")
    # The imported kitchen is playable: the simulated human and the greedy robot finish it.
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "simulate",
            *("--layout", str(tmp_path / "cramped_room.toml")),
            "--planner",
            "greedy",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert '"completed": true' in proc.stdout


def test_import_prints_the_toml_without_out(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "import", str(DATA / "10x15_steak.layout"))
    assert code == 0
    assert out.startswith("# imported from the Overcooked-AI layout 10x15_steak.layout")
    assert 'name = "10x15_steak"' in out


def test_import_refuses_to_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "10x15_steak.toml").write_text("keep", encoding="utf-8")
    code, _, err = run(capsys, "import", str(DATA / "10x15_steak.layout"), "--out", str(tmp_path))
    assert code == 1
    assert "exists (--force overwrites)" in err
    assert (tmp_path / "10x15_steak.toml").read_text(encoding="utf-8") == "keep"


def test_layout_files_in_a_folder_are_listed_and_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "10x15_steak.layout").write_text((DATA / "10x15_steak.layout").read_text(encoding="utf-8"))
    code, out, err = run(capsys, "list", "--layouts-dir", str(tmp_path))
    assert code == 0, err
    # A lab's folder adds to the shipped layouts: its file is listed beside them.
    assert any(line.startswith("10x15_steak") for line in out.splitlines()), out
    assert "10x15_steak" in available_layouts(tmp_path)  # so a study can name it
