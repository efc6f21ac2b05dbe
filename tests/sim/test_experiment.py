"""The paper-table experiment: both planners, paired seeds, the JSON contract and the paired test."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from steakhouse.domain.layout import resolve_layout, sim_set
from steakhouse.sim.experiment import METRICS, format_paired, layout_set, paired_test, paper_table

FAST = {"n_rollouts": 1, "rollout_depth": 2, "abstract_depth": 3}


def test_paper_table_pairs_planners_by_seed() -> None:
    layouts = [resolve_layout("practice")]
    table = paper_table(layouts, runs=2, seed=5, params=FAST)
    keys = sorted((r.planner, r.layout, r.seed) for r in table.results)
    assert keys == sorted((p, "practice", s) for p in ("fov_aware", "baseline") for s in (5, 6))
    assert {s.planner for s in table.overall} == {"fov_aware", "baseline"}
    test = table.paired["timesteps"]
    assert test["n_pairs"] == 2
    assert test["fov_aware_better"] + test["baseline_better"] + test["ties"] == 2
    # Every measure has its paired test, overall and per layout, and the text table lists them.
    assert set(table.paired) == set(METRICS) == {"timesteps", "actions", "kb_gap_mean", "interruptions"}
    assert set(table.paired_per_layout) == {"practice"}
    assert set(table.paired_per_layout["practice"]) == set(METRICS)
    for r in table.results:
        assert r.actions == r.robot_actions + r.human_actions
    text = format_paired(table)
    assert all(m in text for m in METRICS) and "practice" in text and "all" in text


def test_paired_test_counts_and_direction() -> None:
    from steakhouse.sim.episode import EpisodeResult

    def ep(planner: str, seed: int, t: int) -> EpisodeResult:
        return EpisodeResult("x", planner, seed, t, True, 0, 0, 0.0, 0, 0, 0)

    results = [ep("fov_aware", s, 100 + s) for s in range(5)] + [ep("baseline", s, 110 + 2 * s) for s in range(5)]
    out = paired_test(results)
    assert out["n_pairs"] == 5 and out["fov_aware_better"] == 5
    assert out["mean_difference"] < 0 and 0 < out["wilcoxon_p"] <= 1


def test_cli_json_has_every_episode() -> None:
    cmd = [sys.executable, "-m", "steakhouse.cli.main", "experiment", "paper-table", "--runs", "1", "--json"]
    for k, v in FAST.items():
        cmd += ["--param", f"{k}={v}"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=True)
    data = json.loads(out.stdout)
    assert len(data["episodes"]) == 12  # 6 sim-set layouts x 2 planners x 1 run
    assert {"timesteps", "kb_gap_mean", "decision_ms_p95", "completed"} <= set(data["episodes"][0])
    assert {"actions", "interruptions", "redundant_actions"} <= set(data["episodes"][0])
    for metric in METRICS:
        assert data["paired_test"][metric]["n_pairs"] == 6
    assert len(data["paired_test_per_layout"]) == 6
    assert all(t["n_pairs"] == 1 for tests in data["paired_test_per_layout"].values() for t in tests.values())


def test_cli_rejects_bad_param() -> None:
    cmd = [
        sys.executable,
        "-m",
        "steakhouse.cli.main",
        "experiment",
        "paper-table",
        "--runs",
        "1",
        "--param",
        "n_rolouts=3",
    ]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "n_rolouts" in out.stderr


def test_layout_sets() -> None:
    sim = {lay.name for lay in sim_set()}
    others = {lay.name for lay in layout_set("others")}
    assert {lay.name for lay in layout_set("sim")} == sim and len(sim) == 6
    assert others == {"island_3", "peninsula_1", "u_shaped_1"}  # the original maps outside the sim set
    assert {lay.name for lay in layout_set("all")} == sim | others
    with pytest.raises(ValueError, match="layout set"):
        layout_set("everything")


def test_cli_rejects_bad_layout_set() -> None:
    cmd = [sys.executable, "-m", "steakhouse.cli.main", "experiment", "paper-table", "--layouts", "nine"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "layout set" in out.stderr
