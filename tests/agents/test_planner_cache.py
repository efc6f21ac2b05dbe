"""The planners' caches never change a decision: an episode is the same whether the policy is
fresh or has already played other episodes (workers reuse policies across trials)."""

from __future__ import annotations

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.sim.episode import run_episode

FAST = {"n_rollouts": 3, "rollout_depth": 4}


@pytest.mark.parametrize("planner", ["fov_aware", "baseline"])
def test_warm_cache_gives_the_same_episode(planner: str) -> None:
    k = kitchen(resolve_layout("practice"))
    warm = make_policy(planner, k, FAST)
    run_episode(k, warm, seed=11, horizon=120)  # fills the caches with another episode's states
    again = run_episode(k, warm, seed=12, horizon=120)
    fresh = run_episode(k, make_policy(planner, k, FAST), seed=12, horizon=120)
    assert again.digest == fresh.digest
    assert again.timesteps == fresh.timesteps
