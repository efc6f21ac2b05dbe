"""`steakhouse pilot`: model participants through an in-process server, the export, the report."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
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
        assert "Deadline misses" in result["notes"][0]
        assert any("Simulated pilot" in note for note in result["notes"])
    assert body["quality"]["clock"] == "simulated" and body["quality"]["deadline_miss_rate"] == 0.0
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
    assert report.startswith("# Simulated pilot") and "Deadline misses 0.00 %" in report.splitlines()[2]
    assert "3/3" in done.stderr  # the progress bar reached the end


def test_pilot_refuses_bad_usage_and_unknown_studies(quick_dir: Path) -> None:
    assert _pilot("--study", "quick", "--n", "0", "--studies-dir", str(quick_dir)).returncode == 2
    slow = _pilot("--study", "quick", "--n", "2", "--human", "slow", "--studies-dir", str(quick_dir))
    assert slow.returncode == 2 and "cannot play a pilot" in slow.stderr
    missing = _pilot("--study", "nope", "--n", "2", "--studies-dir", str(quick_dir))
    assert missing.returncode == 1 and "no study 'nope'" in missing.stderr and "quick" in missing.stderr


# Columns of trials.csv that measure the machine or are the server's random ids, never the trial.
MACHINE_COLUMNS = (
    "participant_id",
    "trial_id",
    "started_at",
    "ended_at",
    "duration_s",
    "planner_ms_p50",
    "planner_ms_p95",
    "lateness_ms_p50",
    "lateness_ms_p99",
    "lateness_ms_max",
)
BURN_LIMIT_S = 300  # a burner never outlives this, even if the test dies before its finally


@contextlib.contextmanager
def cpu_burners(per_core: int = 2) -> Iterator[list[subprocess.Popen[bytes]]]:
    """Busy processes, `per_core` per core, killed on exit (and bounded by BURN_LIMIT_S)."""
    code = f"import time\nend = time.monotonic() + {BURN_LIMIT_S}\nwhile time.monotonic() < end: pass"
    procs = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(per_core * (os.cpu_count() or 1))]
    try:
        yield procs
    finally:
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.wait(timeout=30)


TINY = QUICK.replace('slug = "quick"', 'slug = "tiny"').replace("horizon = 60", "horizon = 20")


def _measured(out: Path) -> pd.DataFrame:
    frame = pd.read_csv(out / "trials.csv", dtype=str).drop(columns=list(MACHINE_COLUMNS))
    return frame.sort_values(["ext_PROLIFIC_PID", "position"]).reset_index(drop=True)


def _tiny_pilot(studies: Path, out: Path) -> dict[str, object]:
    from steakhouse.bots.pilot import local_server, run_pilot

    with local_server(studies_dir=studies, simulated_seed=5) as server:
        result = run_pilot(
            server.base_url,
            server.admin_token,
            "tiny",
            n=2,
            seed=5,
            out=out,
            dvs=("kb_gap_mean", "interruptions"),
            simulated_clock=True,
            prefix="pilot-5",
        )
    return result.to_json_dict()


def test_pilot_on_the_simulated_clock_does_not_depend_on_load(tmp_path: Path) -> None:
    """The same seed gives the same trials and the same analysed numbers on an idle machine and
    beside two busy processes per core (server/game/sim_clock.py). In process: the CLI's own
    path is the test above."""
    studies = tmp_path / "studies"
    studies.mkdir()
    (studies / "tiny.toml").write_text(TINY, encoding="utf-8")
    quiet = _tiny_pilot(studies, tmp_path / "quiet")
    with cpu_burners(per_core=2):
        busy = _tiny_pilot(studies, tmp_path / "busy")
    assert quiet == busy  # every analysed number, to the bit, and the quality line
    assert quiet["quality"]["deadline_miss_rate"] == 0.0  # type: ignore[index]
    pd.testing.assert_frame_equal(_measured(tmp_path / "quiet"), _measured(tmp_path / "busy"))
