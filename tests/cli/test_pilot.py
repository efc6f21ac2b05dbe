"""`steakhouse pilot`: model participants through an in-process server, the export, the report."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

QUICK = """
slug = "quick"
title = "quick pilot"
tick_hz = 4.0
horizon = 60
consent = "Test consent."
instructions = "Test instructions."

[factors]
planner = ["greedy", "fov_aware"]
layout = ["island_1", "u_shaped_3"]

[planners.fov_aware]
n_rollouts = 1
rollout_depth = 4

[questionnaire]
preset = "likert"

[completion]
code = "QUICK-OK"
"""


@pytest.fixture(scope="module")
def quick_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("studies")
    (directory / "quick.toml").write_text(QUICK, encoding="utf-8")
    return directory


def _pilot(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", "pilot", *args],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


def test_pilot_plays_exports_and_reports(quick_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = _pilot(
        "--study",
        "quick",
        "--n",
        "3",
        "--seed",
        "7",
        "--out",
        str(out),
        "--json",
        "--studies-dir",
        str(quick_dir),
        "--tick-hz",
        "30",
        "--concurrency",
        "3",
    )
    assert done.returncode == 0, done.stderr
    body = json.loads(done.stdout)
    assert body["n"] == 3 and body["seed"] == 7
    for dv in ("kb_gap_mean", "interruptions"):
        result = body[dv]
        assert result["n_subjects"] == 3
        assert set(result["effects"]) == {"planner", "layout", "planner:layout"}
        assert "Simulated pilot" in result["notes"][0]
    for name in (
        "trials.csv",
        "events.csv",
        "questionnaires.csv",
        "participants.csv",
        "codebook.md",
        "report.md",
        "report.html",
    ):
        assert (out / name).is_file(), name
    assert list(out.glob("*_interaction.png"))
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "Repeated-measures ANOVA" in report and "simulated pilot of quick" in report
    assert "3/3" in done.stderr  # the progress bar reached the end


def test_pilot_refuses_bad_usage_and_unknown_studies(quick_dir: Path) -> None:
    assert _pilot("--study", "quick", "--n", "0", "--studies-dir", str(quick_dir)).returncode == 2
    missing = _pilot("--study", "nope", "--n", "2", "--studies-dir", str(quick_dir))
    assert missing.returncode == 1 and "no study 'nope'" in missing.stderr and "quick" in missing.stderr
