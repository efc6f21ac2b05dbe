"""`study check` refuses planner parameters the engine would refuse when a trial starts."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _check(path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", "study", "check", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_shipped_studies_have_valid_planner_parameters() -> None:
    for path in sorted((REPO / "studies").glob("*.toml")):
        out = _check(path)
        assert out.returncode == 0, out.stdout + out.stderr


def test_typo_and_out_of_range_parameters_are_named(tmp_path: Path) -> None:
    text = (REPO / "studies" / "paper_2x2.toml").read_text(encoding="utf-8")
    text = text.replace("n_rollouts = 4", "n_rolouts = 4", 1).replace("gamma = 0.97", "gamma = 7.0", 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    out = _check(bad)
    assert out.returncode == 1
    report = out.stdout + out.stderr
    assert "planners.fov_aware" in report and "n_rolouts" in report and "gamma" in report
