"""The batch runner behind `simulate` and `experiment paper-table`."""

from __future__ import annotations

import time

import numpy as np
import pytest
from steakhouse.domain.layout import resolve_layout, sim_set
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import RunConfig, format_table, make_config, run_many, summarise

PRACTICE = resolve_layout("practice")
ISLAND = resolve_layout("island_1")


def test_seeds_run_from_seed_on_every_layout_in_layout_major_order() -> None:
    seen: list[tuple[str, int]] = []
    results = run_many([PRACTICE, ISLAND], "greedy", 3, 40, progress=lambda r: seen.append((r.layout, r.seed)))
    order = [(r.layout, r.seed) for r in results]
    assert order == [
        ("practice", 40),
        ("practice", 41),
        ("practice", 42),
        ("island_1", 40),
        ("island_1", 41),
        ("island_1", 42),
    ]
    assert seen == order
    assert all(r.planner == "greedy" and r.completed for r in results)


def test_a_batch_equals_its_single_runs() -> None:
    batch = run_many([PRACTICE], "greedy", 2, 5)
    again = run_many([PRACTICE], "greedy", 1, 6)
    assert batch[1].digest == again[0].digest


def test_options_reach_the_episode() -> None:
    short = run_many([ISLAND], "greedy", 1, 0, horizon=25)[0]
    assert short.timesteps == 25 and not short.completed
    perfect = run_many([PRACTICE], "greedy", 1, 0, perfect_human=True)[0]
    assert perfect.kb_gap_max == 0
    narrow = run_many([PRACTICE], "greedy", 1, 0, fov=FovConfig(30))[0]
    wide = run_many([PRACTICE], "greedy", 1, 0, fov=FovConfig(360))[0]
    assert wide.kb_gap_mean < narrow.kb_gap_mean
    slow = run_many([PRACTICE], "greedy", 1, 0, kb_delay=8)[0]
    assert slow.kb_gap_mean > run_many([PRACTICE], "greedy", 1, 0, kb_delay=1)[0].kb_gap_mean


def test_clock_times_decisions() -> None:
    timed = run_many([PRACTICE], "greedy", 1, 0, clock=time.perf_counter)[0]
    assert len(timed.decision_ms) == timed.timesteps and min(timed.decision_ms) >= 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"planner": "nope"}, "unknown planner 'nope'"),
        ({"params": {"depth": 2}}, "planner 'greedy' takes no parameters"),
        ({"runs": 0}, "runs must be >= 1"),
        ({"seed": -3}, "seed must be non-negative"),
        ({"kb_delay": 0}, "kb_delay must be >= 1"),
        ({"horizon": 0}, "horizon must be >= 1"),
        ({"budget_seconds": 0.5}, "a time budget needs a clock"),
        ({"layouts": []}, "no layouts to run"),
    ],
)
def test_bad_input_fails_before_any_episode(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"layouts": [PRACTICE], "planner": "greedy", "runs": 1, "seed": 0, **kwargs}
    calls: list[EpisodeResult] = []
    with pytest.raises((KeyError, ValueError), match=message):
        run_many(progress=calls.append, **args)  # type: ignore[arg-type]
    assert calls == []


def test_config_is_hashable_and_describes_itself() -> None:
    cfg = make_config("greedy", {"b": 1, "a": True}, fov=FovConfig(90, 5.0, True), kb_delay=2)
    assert isinstance(cfg, RunConfig) and hash(cfg) == hash(
        make_config("greedy", {"a": True, "b": 1}, fov=FovConfig(90, 5.0, True), kb_delay=2)
    )
    assert cfg.params == (("a", True), ("b", 1))
    assert cfg.describe(PRACTICE) == {
        "params": {"a": True, "b": 1},
        "fov_degrees": 90,
        "fov_range": 5.0,
        "occlusion": True,
        "kb_delay": 2,
        "horizon": PRACTICE.horizon,
        "perfect_human": False,
        "human": "greedy",  # the simulated human (agents/humans/), greedy unless the run says otherwise
        "human_params": {},
    }


def fake(layout: str, timesteps: int, gap: float, done: bool, ms: list[float], planner: str = "p") -> EpisodeResult:
    return EpisodeResult(layout, planner, 0, timesteps, done, timesteps - 1, timesteps - 2, gap, 2, 0, 0, ms)


def test_summarise_means_sds_and_pooled_percentiles() -> None:
    results = [
        fake("a", 100, 1.0, True, [1.0, 2.0]),
        fake("a", 120, 2.0, False, [3.0, 4.0, 5.0]),
        fake("b", 90, 0.5, True, []),
        fake("a", 10, 0.0, True, [9.0], planner="q"),
    ]
    rows = summarise(results)
    assert [(r.layout, r.planner, r.runs) for r in rows] == [("a", "p", 2), ("b", "p", 1), ("a", "q", 1)]
    a = rows[0]
    assert a.timesteps_mean == 110 and a.timesteps_sd == pytest.approx(np.std([100, 120], ddof=1))
    assert a.completed == 1 and a.completion_rate == 0.5
    assert a.kb_gap_mean == 1.5 and a.kb_gap_sd == pytest.approx(np.std([1.0, 2.0], ddof=1))
    assert a.decision_ms_p50 == 3.0 and a.decision_ms_p95 == pytest.approx(np.percentile([1, 2, 3, 4, 5], 95))
    assert a.robot_actions_mean == 109 and a.human_actions_mean == 108
    assert rows[1].timesteps_sd == 0.0 and rows[1].decision_ms_p50 == 0.0  # one run, no decisions timed
    overall = summarise(results, by=("planner",))
    assert [(r.layout, r.planner, r.runs) for r in overall] == [("all", "p", 3), ("all", "q", 1)]
    assert rows[0].to_dict()["completion_rate"] == 0.5
    with pytest.raises(ValueError, match="can only group by"):
        summarise(results, by=("seed",))


def test_format_table_has_one_line_per_row() -> None:
    rows = summarise(run_many(sim_set()[:2], "greedy", 2, 0))
    text = format_table(rows)
    lines = text.splitlines()
    assert lines[0].split()[:3] == ["layout", "planner", "runs"] and set(lines[1]) <= {"-", " "}
    assert len(lines) == 2 + len(rows)
    assert all(" ± " in line and "%" in line for line in lines[2:])
