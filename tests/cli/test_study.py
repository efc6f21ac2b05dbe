"""`steakhouse study check`: exit codes and messages naming file and field."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def run_check(*files: Path | str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", "study", "check", *map(str, files)],
        capture_output=True,
        text=True,
        cwd=REPO,
        check=False,
    )


def test_shipped_studies_check_clean() -> None:
    result = run_check(REPO / "studies" / "paper_2x2.toml", REPO / "studies" / "demo.toml")
    assert result.returncode == 0, result.stderr
    assert "paper_2x2.toml: ok: study 'paper_2x2', 4 conditions, 4 orders" in result.stdout


def test_bad_file_fails_with_every_problem(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'slug = "bad"\ntitle = "t"\nconsent = "c"\ninstructions = "i"\nkb_dealy = 3\n'
        '[factors]\nplanner = ["greedy"]\nlayout = ["island_1"]\n'
    )
    result = run_check(bad)
    assert result.returncode == 1
    assert f"{bad}: kb_dealy: unknown key" in result.stderr
    assert f"{bad}: completion: required key is missing" in result.stderr


def test_one_bad_file_among_good_ones_fails_and_names_it(tmp_path: Path) -> None:
    text = (REPO / "studies" / "demo.toml").read_text().replace('"island_1"', '"nowhere"')
    bad = tmp_path / "demo_bad.toml"
    bad.write_text(text)
    result = run_check(REPO / "studies" / "demo.toml", bad)
    assert result.returncode == 1
    assert "demo.toml: ok" in result.stdout
    assert f"{bad}: factors.layout[1]: unknown layout 'nowhere'" in result.stderr


def test_missing_file_is_a_problem_not_a_crash(tmp_path: Path) -> None:
    result = run_check(tmp_path / "absent.toml")
    assert result.returncode == 1
    assert "absent.toml: cannot read" in result.stderr
