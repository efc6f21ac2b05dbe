"""`steakhouse export --study SLUG --out DIR`: the study named as in every other command."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def export(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", "export", *args], capture_output=True, text=True, timeout=60
    )


def test_study_option_is_read(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'none.db'}"
    proc = export("--study", "demo", "--out", str(tmp_path / "out"), "--database-url", url)
    assert proc.returncode == 1
    assert "no database at" in proc.stderr


def test_missing_study_is_a_usage_error(tmp_path: Path) -> None:
    proc = export("--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "--study SLUG" in proc.stderr


def test_two_different_studies_are_refused(tmp_path: Path) -> None:
    proc = export("demo", "--study", "other", "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "two different studies" in proc.stderr
