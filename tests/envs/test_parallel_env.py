"""The PettingZoo environment: PettingZoo's own checkers, the human's FOV mask, determinism."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test
from steakhouse.agents.human_model import GreedyHuman
from steakhouse.agents.registry import make_policy
from steakhouse.domain.seeding import make_rng
from steakhouse.envs import parallel_env
from steakhouse.envs.observation import GRID_SIZE, PLANE_NAMES, PLANES

DYNAMIC = PLANE_NAMES.index("partner")  # planes from here on are masked by the human's FOV
WORLD = PLANE_NAMES.index("counter_meat")  # objects and station contents from here on
SELF, PARTNER = PLANE_NAMES.index("self"), PLANE_NAMES.index("partner")


@pytest.mark.parametrize("layout", ["island_1", "practice"])
def test_pettingzoo_parallel_api_test(layout: str) -> None:
    parallel_api_test(parallel_env(layout=layout), num_cycles=1000)


def test_pettingzoo_parallel_seed_test() -> None:
    parallel_seed_test(lambda: parallel_env(layout="island_1"), num_cycles=500)


def _random_episode(seed: int, ticks: int = 400) -> list[tuple[dict, dict]]:
    """(observations, infos) after every step of a random joint policy."""
    env = parallel_env(layout="island_1", horizon=ticks)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    while env.agents:
        obs, _, _, _, infos = env.step({a: int(rng.integers(6)) for a in env.agents})
        out.append((obs, infos))
    return out


def test_the_humans_observation_shows_nothing_outside_its_fov() -> None:
    env = parallel_env(layout="island_1", horizon=300)
    obs, _ = env.reset(seed=1)
    fov = env._kitchen.knowledge.fov
    rng = np.random.default_rng(1)
    hidden_somewhere = robot_hidden = 0
    while env.agents:
        state = env._episode.state
        human, robot = obs["human"], obs["robot"]
        h, w = env.options.layout.height, env.options.layout.width
        view = np.zeros(human["grid"].shape[1:], bool)  # the padded grid; the kitchen is top-left
        view[:h, :w] = fov.view(state.human.pos, state.human.facing)
        assert np.array_equal(human["grid"][PLANE_NAMES.index("human_view")], view.astype(np.float32))
        outside = ~view
        assert not human["grid"][DYNAMIC:, outside].any()  # nothing of the world beyond the FOV
        # inside the FOV the human sees what the robot sees (the world as it is)
        assert np.array_equal(human["grid"][WORLD:, view], robot["grid"][WORLD:, view])
        assert np.array_equal(human["grid"][PARTNER, view], robot["grid"][SELF, view])
        hidden_somewhere += int(robot["grid"][DYNAMIC:, outside].any())
        robot_visible = bool(view[state.robot.pos[1], state.robot.pos[0]])
        if robot_visible:
            assert np.array_equal(human["agents"][1], robot["agents"][0])
        else:
            robot_hidden += 1
            assert not human["agents"][1].any()
        assert np.array_equal(robot["agents"][1], human["agents"][0])  # the robot always sees the human
        obs, *_ = env.step({a: int(rng.integers(6)) for a in env.agents})
    assert hidden_somewhere > 0 and robot_hidden > 0  # the mask had something to hide


def test_observations_are_in_their_space_and_fixed_shape() -> None:
    env = parallel_env(layout="island_1")
    obs, _ = env.reset(seed=0)
    layout = env.options.layout
    for agent in env.possible_agents:
        assert env.observation_space(agent).contains(obs[agent])
        assert obs[agent]["grid"].shape == (PLANES, *GRID_SIZE)  # padded: the same on every layout
        real = obs[agent]["grid"][PLANE_NAMES.index("real")]
        assert real.sum() == layout.height * layout.width and real[: layout.height, : layout.width].all()


def test_same_actions_same_episode_and_infos_report_the_kb() -> None:
    a, b = _random_episode(5), _random_episode(5)
    assert len(a) == len(b)
    for (obs_a, info_a), (obs_b, info_b) in zip(a, b, strict=True):
        for agent in ("human", "robot"):
            mask_a, mask_b = info_a[agent].pop("action_mask"), info_b[agent].pop("action_mask")
            assert np.array_equal(mask_a, mask_b)
        assert info_a == info_b
        for agent in ("human", "robot"):
            for key in obs_a[agent]:
                assert np.array_equal(obs_a[agent][key], obs_b[agent][key])
    assert any(info["human"]["kb_gap"] > 0 for _, info in a)  # the human's KB lags the world


def test_a_served_dish_rewards_both_and_the_end_is_terminal() -> None:
    env = parallel_env(layout="practice", reward="dishes", step_cost=0.01)
    env.reset(seed=0)
    rewards, last = [], None
    k = env._kitchen  # both agents played by the study's simulated human and greedy robot
    human, robot = GreedyHuman(k), make_policy("greedy", k, {})
    state = env._episode.state
    mind, memory, events = human.initial(state), robot.initial_memory(state), ()
    while env.agents:
        h, mind = human.act(mind, state, make_rng(0, "human", state.tick))
        decision = robot.decide(state, memory, events, make_rng(0, "robot", state.tick), None)
        memory = decision.memory
        _, reward, term, trunc, _ = env.step({"human": int(h), "robot": int(decision.action)})
        state, events = env._episode.state, env._episode.events
        mind = replace(mind, kb=env._episode.kb)
        rewards.append(reward["human"])
        assert reward["human"] == reward["robot"]
        last = (term, trunc)
    assert last == ({"human": True, "robot": True}, {"human": False, "robot": False})
    assert round(sum(r + 0.01 for r in rewards)) == env.options.layout.orders
    assert env.agents == []


def test_bad_input_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="horizon"):
        parallel_env(horizon=0)
    with pytest.raises(ValueError, match="step_cost"):
        parallel_env(step_cost=-1)
    with pytest.raises(ValueError, match="reward must be one of"):
        parallel_env(reward="points")
    with pytest.raises(ValueError, match="grid_size"):
        parallel_env(grid_size=(5, 5))
    env = parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"human": 4, "robot": 4})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="robot: action"):
        env.step({"human": 4, "robot": 9})
    with pytest.raises(ValueError, match="missing"):
        env.step({"human": 4})
    with pytest.raises(KeyError, match="no agent"):
        env.observation_space("chef")
