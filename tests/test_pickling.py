"""Everything a trainer or a sweep ships to another process round-trips through pickle,
cloudpickle and copy.deepcopy, compiled (mypyc, steakhouse/_native.py) and pure alike: the
engine's state classes, a Kitchen and its tables, the planners, both environments, and an
environment in mid-episode (the copy goes on exactly as the original)."""

from __future__ import annotations

import copy
import pickle
from collections.abc import Callable
from typing import Any

import cloudpickle
import numpy as np
import pytest
from steakhouse import _native
from steakhouse.agents.context import kitchen
from steakhouse.agents.planners.abstract import AbstractValuer
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.agents.planners.rollout import RolloutEnd
from steakhouse.agents.registry import make_policy
from steakhouse.domain import subtasks
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.paths import PathTables
from steakhouse.domain.rules import Event
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import AgentState, WorldState, initial_state
from steakhouse.envs import RobotEnv, parallel_env
from steakhouse.perception.fov import FovConfig
from steakhouse.perception.knowledge import KbVariable, KnowledgeBase, KnowledgeModel

COPIES: dict[str, Callable[[Any], Any]] = {
    "pickle": lambda o: pickle.loads(pickle.dumps(o, protocol=pickle.HIGHEST_PROTOCOL)),
    "cloudpickle": lambda o: cloudpickle.loads(cloudpickle.dumps(o)),
    "deepcopy": copy.deepcopy,
}
K = kitchen(resolve_layout("island_1"), FovConfig(), 3)


def test_the_build_in_use_is_reported() -> None:
    # Run with the compiled modules too (CI's `make test` builds them): both must pass.
    assert _native.mode() in ("compiled", "pure")


@pytest.mark.parametrize("how", COPIES)
def test_state_classes_round_trip_equal(how: str) -> None:
    state = initial_state(K.layout)
    kb = K.knowledge.initial(state)
    values: list[Any] = [
        state,
        state.human,
        AgentState((1, 2), (0, 1), "meat"),
        kb,
        Event("deliver", 1, "dish", (3, 4)),
        KbVariable("grill@1,0", "grill", (1, 0), 0),
        next(iter(subtasks.SPECS.values())),
        RolloutEnd(state, kb, "pickup_meat", 1.5, 0.9),
        K.layout,
    ]
    for value in values:
        again = COPIES[how](value)
        assert type(again) is type(value) and again == value
        if isinstance(value, WorldState | AgentState | KnowledgeBase):
            assert hash(again) == hash(value)


@pytest.mark.parametrize("how", COPIES)
def test_a_kitchen_and_its_tables_are_rebuilt_from_their_inputs(how: str) -> None:
    paths = COPIES[how](K.paths)
    assert isinstance(paths, PathTables) and paths.layout == K.layout and paths.targets == K.paths.targets
    assert np.array_equal(paths.dist, K.paths.dist) and paths.index == K.paths.index
    agent = initial_state(K.layout).robot
    target = K.paths.targets[0]
    assert paths.distance(agent, target) == K.paths.distance(agent, target)
    assert paths.best_actions(agent, target) == K.paths.best_actions(agent, target)
    model = COPIES[how](K.knowledge)
    assert isinstance(model, KnowledgeModel) and (model.layout, model.delay, model.keys) == (
        K.layout,
        K.knowledge.delay,
        K.knowledge.keys,
    )
    again = COPIES[how](K)
    assert (again.layout, again.fov, again.kb_delay) == (K.layout, K.fov, K.kb_delay)
    state = initial_state(K.layout)
    assert again.knowledge.initial(state) == K.knowledge.initial(state)
    valuer = COPIES[how](AbstractValuer(K, PlannerConfig()))
    assert valuer.value(state, None) == AbstractValuer(K, PlannerConfig()).value(state, None)


@pytest.mark.parametrize("how", COPIES)
@pytest.mark.parametrize("planner", ["fov_aware", "baseline", "greedy"])
def test_a_planner_copy_decides_as_the_original(how: str, planner: str) -> None:
    policy = make_policy(planner, K, {"n_rollouts": 2, "rollout_depth": 4} if planner != "greedy" else {})
    state = initial_state(K.layout)
    memory = policy.initial_memory(state)
    first = policy.decide(state, memory, (), make_rng(0, "robot", 0), None)  # warm memos, then copy
    again = COPIES[how](policy)
    for each in (policy, again):
        assert each.decide(state, memory, (), make_rng(0, "robot", 0), None).action == first.action


def _same_obs(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same_obs(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same_obs(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return bool(np.array_equal(a, b))
    return bool(a == b)


@pytest.mark.parametrize("how", COPIES)
def test_a_robot_env_in_mid_episode_goes_on_as_the_original(how: str) -> None:
    env = RobotEnv(layout="island_1")
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(25):
        env.step(int(rng.integers(6)))
    twin = COPIES[how](env)
    actions = [int(a) for a in rng.integers(6, size=60)]
    for action in actions:
        one, two = env.step(action), twin.step(action)
        assert _same_obs(one, two)
    # and the next episode (its seed drawn from the env's generator) too
    assert _same_obs(env.reset(), twin.reset())


@pytest.mark.parametrize("how", COPIES)
def test_a_parallel_env_in_mid_episode_goes_on_as_the_original(how: str) -> None:
    env = parallel_env(layout="practice")
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(10):
        env.step({a: int(rng.integers(6)) for a in env.agents})
    twin = COPIES[how](env)
    for _ in range(40):
        actions = {a: int(rng.integers(6)) for a in env.agents}
        assert _same_obs(env.step(actions), twin.step(actions))
    fresh = COPIES[how](parallel_env(layout="practice"))
    assert _same_obs(fresh.reset(seed=0), parallel_env(layout="practice").reset(seed=0))
