"""Power by simulation recovers a planted effect and keeps a null factor near alpha.

Planted: a robot that never moves (the human does everything, and nothing changes out of its
sight but the grill) against the greedy robot. Null: two layouts that are the same kitchen under
two names. The pool is played in this process so the test's own planner is registered.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from steakhouse.agents.base import Decision
from steakhouse.agents.registry import register
from steakhouse.analysis.power import simulate_power, wilson
from steakhouse.bots.power import Condition, PowerDesign, build_pool, by_condition, episode_jobs
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import Action


class Idle:
    name = "idle"

    def initial_memory(self, state: Any) -> None:
        return None

    def decide(self, state: Any, memory: Any, events: Any, rng: Any, budget: Any = None) -> Decision:
        return Decision(Action.STAY, None)


@pytest.fixture(scope="module")
def pool() -> dict:
    register("idle", lambda kitchen, params: Idle())
    island = resolve_layout("island_1")
    twin = replace(island, name="island_twin")
    conditions = tuple(
        Condition(planner, layout, (), 150) for planner in ("greedy", "idle") for layout in (island, twin)
    )
    design = PowerDesign("planted", conditions, noise=0.2)
    episodes = build_pool(design, per_level=5, seed=5, workers=1)
    assert len(episodes) == len(episode_jobs(design, 5, 5)) == 4 * 6 * 5
    assert len({e.seed for e in episodes}) == len(episodes)
    return by_condition(episodes)


def test_a_planted_effect_has_power_near_one_and_a_null_factor_near_alpha(pool: dict) -> None:
    result = simulate_power(
        pool, ("planner", "layout"), ("kb_gap_mean",), [4, 10], sims=120, alpha=0.05, rng=np.random.default_rng(1)
    )
    power = result.to_json_dict()
    assert power["sims"] == 120 and power["alpha"] == 0.05
    planner = power["effects"]["kb_gap_mean planner"]
    assert planner["10"]["power"] >= 0.9
    assert planner["10"]["power"] >= planner["4"]["power"]
    layout = power["effects"]["kb_gap_mean layout"]["10"]
    assert layout["power"] <= 0.15 and layout["ci"][0] <= 0.06
    assert "kb_gap_mean planner | layout=island_1" in power["effects"]


def test_wilson_interval() -> None:
    lo, hi = wilson(0, 20)
    assert lo == 0.0 and 0.15 < hi < 0.17
    lo, hi = wilson(10, 20)
    assert lo < 0.5 < hi and abs((lo + hi) / 2 - 0.5) < 1e-12
