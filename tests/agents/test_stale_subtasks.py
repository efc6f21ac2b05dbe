"""`stale_subtasks` k: the modelled human keeps choosing on its rolled-out KB for its next k
subtasks in the abstract look-ahead (agents/planners/abstract.py). k = 1 is the paper's value;
with k > 1 a stale belief costs the trips it causes, and whole episodes stay deterministic."""

from __future__ import annotations

from dataclasses import replace

import pytest
from pydantic import ValidationError
from steakhouse.agents.context import kitchen
from steakhouse.agents.planners import HierarchicalPlanner
from steakhouse.agents.registry import check_params, make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import AgentState, WorldState, initial_state
from steakhouse.sim.episode import run_episode

PRACTICE = resolve_layout("practice")  # one grill (8,3), board, sink; meat at (8,4)
K = kitchen(PRACTICE)
SMALL = {"n_rollouts": 2, "rollout_depth": 3, "abstract_depth": 8}

# The robot has just put meat on the grill behind the human's back: the world's grill is cooking,
# the human's KB still says empty, its hands are empty and its next subtask is free.
LOADED = replace(
    initial_state(PRACTICE),
    tick=5,
    agents=(AgentState((3, 2), (1, 0)), AgentState((6, 2), (1, 0))),
    grills=(0,),
    boards=(None,),
    sinks=(None,),
)


def planner(**params: object) -> HierarchicalPlanner:
    policy = make_policy("fov_aware", K, {**SMALL, **params})
    assert isinstance(policy, HierarchicalPlanner)
    return policy


def kbs(state: WorldState) -> tuple[tuple[str, ...], tuple[str, ...]]:
    world = K.knowledge.statuses(state)
    stale = tuple("empty" if v.kind == "grill" else x for v, x in zip(K.knowledge.vars, world, strict=True))
    return world, stale


def test_k1_is_the_papers_value_whatever_the_kb() -> None:
    valuer = planner().valuer
    _, stale = kbs(LOADED)
    then = valuer.next_choice(stale, None, None)
    assert valuer.value(LOADED, None, then, stale) == valuer.value(LOADED, None, then)


def test_a_stale_kb_costs_more_the_longer_the_human_acts_on_it() -> None:
    world, stale = kbs(LOADED)
    values = {}
    for k in (1, 2):
        valuer = planner(stale_subtasks=k).valuer
        then = valuer.next_choice(stale, None, None)
        assert then is not None and "pickup_meat" in then  # it believes the grill empty
        values[k] = valuer.value(LOADED, None, then, stale if k > 1 else None)
        if k == 2:
            # On the KB that matches the world at s' the same human loses less.
            informed = valuer.value(LOADED, None, valuer.next_choice(world, None, None), world)
            assert informed > values[2]
    # k = 1: after fetching the meat it knows the grill is full and sets the meat down at once;
    # k = 2: it carries the meat to the grill first, and only there sees the steak cooking.
    assert values[2] < values[1]


@pytest.mark.parametrize("k", [0, 7])
def test_k_out_of_range_is_refused(k: int) -> None:
    with pytest.raises(ValidationError, match="stale_subtasks"):
        check_params("fov_aware", {"stale_subtasks": k})


def test_k2_episodes_replay_and_the_baseline_ignores_it() -> None:
    runs = [run_episode(K, make_policy("fov_aware", K, {**SMALL, "stale_subtasks": 2}), 4, horizon=60) for _ in "ab"]
    assert runs[0].digest == runs[1].digest
    base = [run_episode(K, make_policy("baseline", K, {**SMALL, "stale_subtasks": k}), 4, horizon=60) for k in (1, 3)]
    assert base[0].digest == base[1].digest
