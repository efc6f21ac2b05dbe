"""`make serve` on a fresh machine says what it is doing: every command of the first-run setup
(venv, pip, the mypyc compile) is announced by a progress line with its expected time."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_first_run_announces_each_step(tmp_path: Path) -> None:
    if shutil.which("make") is None:
        pytest.skip("make not installed")
    venv = tmp_path / "venv"
    # --dry-run --always-make prints the recipe for a fresh venv without running it.
    proc = subprocess.run(
        # --no-print-directory: under `make test` this is a sub-make, which would add its
        # "Entering directory" lines to the recipe's.
        ["make", "--no-print-directory", "--dry-run", "--always-make", f"VENV={venv}", f"{venv}/.installed"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    # The stamp's `touch` is bookkeeping, not a step anyone waits for.
    lines = [line for line in proc.stdout.splitlines() if line.strip() and not line.startswith("touch ")]
    steps = [line for line in lines if not line.startswith("echo ")]
    announced = [line for line in lines if line.startswith("echo ")]
    assert len(steps) >= 4
    assert len(announced) >= len(steps) + 1  # a line per step, plus the overall one
    for i, line in enumerate(lines):
        if line.startswith("echo "):
            continue
        before = lines[i - 1]
        assert before.startswith("echo "), f"no progress line before {line!r}"
    assert any("mypyc" in line and "min" in line for line in announced)
    assert "min)" in announced[0]
