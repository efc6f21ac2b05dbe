"""The conventions trainers rely on: checkers with every option, render modes, action masks, the
global state, reset options, one observation shape, the rewards and the end-of-episode stats."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test
from steakhouse.agents.humans import Population, Trait
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.rules import step as rules_step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import ACTIONS, Action, initial_state
from steakhouse.envs import ENV_ID, MAX_EPISODE_STEPS, RobotEnv, parallel_env
from steakhouse.envs.observation import GRID_SIZE, PLANES, flat_size
from steakhouse.envs.render import CELL
from steakhouse.envs.reward import potential

TWO = ["island_1", "practice"]


@pytest.mark.parametrize(
    "options",
    [{"flatten": True}, {"reward": "shaped"}, {"render_mode": "rgb_array"}, {"render_mode": "ansi"}, {"layout": TWO}],
)
def test_gymnasium_check_env_passes_with_each_option(options: dict) -> None:
    env = gymnasium.make(ENV_ID, **options).unwrapped  # made: check_env then tests the render modes too
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


def test_pettingzoo_checkers_pass_on_an_env_that_draws_its_layout() -> None:
    parallel_api_test(parallel_env(layout=TWO, flatten=True), num_cycles=300)
    parallel_seed_test(lambda: parallel_env(layout=TWO), num_cycles=300)
    seen = {parallel_env(layout=TWO).reset(seed=s)[1]["robot"]["layout"] for s in range(12)}
    assert seen == set(TWO)  # the seed decides the draw; both layouts come up


def test_registration_sets_max_episode_steps() -> None:
    env = gymnasium.make(ENV_ID)
    assert env.spec is not None and env.spec.max_episode_steps == MAX_EPISODE_STEPS == 400


def _greedy_episode(env: RobotEnv, seed: int) -> tuple[list[float], list[dict]]:
    """The greedy planner as the robot until the end: (rewards, infos of every step)."""
    env.reset(seed=seed)
    robot = make_policy("greedy", env.kitchen, {})
    state = env._episode.state
    memory, events = robot.initial_memory(state), ()
    rewards, infos = [], []
    while True:
        decision = robot.decide(state, memory, events, make_rng(seed, "robot", state.tick), None)
        memory = decision.memory
        _, reward, terminated, truncated, info = env.step(int(decision.action))
        rewards.append(reward)
        infos.append(info)
        state, events = env._episode.state, env._episode.events
        if terminated or truncated:
            return rewards, infos


def test_rewards_and_end_of_episode_stats() -> None:
    dishes, _ = _greedy_episode(RobotEnv(layout="practice", reward="dishes"), 0)
    time, infos = _greedy_episode(RobotEnv(layout="practice"), 0)
    shaped, _ = _greedy_episode(RobotEnv(layout="practice", reward="shaped", shaping_gamma=1.0), 0)
    ticks = len(dishes)
    assert sum(dishes) == resolve_layout("practice").orders
    assert sum(time) == pytest.approx(sum(dishes) - 0.01 * ticks)
    # potential-based: with gamma 1 the shaping telescopes to phi(end) - phi(start) = 0 - 0
    assert sum(shaped) == pytest.approx(sum(time))
    assert any(s != t for s, t in zip(shaped, time, strict=True))  # but it moves reward earlier
    stats = infos[-1]["episode_stats"]
    assert all("episode_stats" not in i for i in infos[:-1])
    assert stats["ticks"] == ticks and stats["completed"] and stats["delivered"] == stats["orders"]
    assert stats["kb_gap_mean"] == pytest.approx(np.mean([i["kb_gap"] for i in infos]))
    assert stats["interruptions"] == sum(i["interrupt"] for i in infos)
    assert stats["return"] == pytest.approx(sum(time))


def test_the_potential_counts_work_in_progress_bounded_by_the_orders_left() -> None:
    layout = resolve_layout("practice")
    start = initial_state(layout)
    assert potential(layout, start) == 0.0
    cooking = start.__class__(
        start.tick, start.agents, tuple(0 for _ in start.grills), start.boards, start.sinks, orders=1
    )
    done_cooking = start.__class__(
        start.tick, start.agents, tuple(layout.cook_time for _ in start.grills), start.boards, start.sinks, orders=1
    )
    assert 0 < potential(layout, cooking) < potential(layout, done_cooking) <= 1.0


def test_reset_and_step_infos_have_the_same_keys() -> None:
    env = RobotEnv(layout="practice")
    _, first = env.reset(seed=0)
    _, _, _, _, later = env.step(4)
    assert first.keys() == later.keys()
    penv = parallel_env(layout="practice")
    _, first_p = penv.reset(seed=0)
    later_p = penv.step({"human": 4, "robot": 4})[-1]
    assert all(first_p[a].keys() == later_p[a].keys() for a in penv.possible_agents)


def test_masked_actions_do_nothing_and_the_rest_do_something() -> None:
    env = RobotEnv(layout="island_1")
    env.reset(seed=2)
    rng = np.random.default_rng(2)
    masked = 0
    for _ in range(150):
        state, layout = env._episode.state, env.layout
        mask = env.action_masks()
        assert mask.dtype == bool and mask[Action.STAY]
        idle, _ = rules_step(layout, state, (Action.STAY, Action.STAY))
        for action in ACTIONS:
            after, _ = rules_step(layout, state, (Action.STAY, action))
            assert (after.robot != idle.robot or after != idle) == bool(mask[action]) or action == Action.STAY
        masked += int((~mask).sum())
        _, _, terminated, truncated, info = env.step(int(rng.integers(6)))
        assert np.array_equal(info["action_mask"].astype(bool), env.action_masks())
        if terminated or truncated:
            break
    assert masked > 0
    penv = parallel_env(layout="practice")
    _, infos = penv.reset(seed=0)
    assert np.array_equal(infos["robot"]["action_mask"], penv.action_mask("robot"))


def test_one_observation_shape_on_every_layout_and_flatten() -> None:
    shapes = set()
    for name in ("island_1", "practice", "u_shaped_2", "generated_7"):
        obs, _ = RobotEnv(layout=name).reset(seed=0)
        shapes.add(obs["grid"].shape)
        flat, _ = RobotEnv(layout=name, flatten=True).reset(seed=0)
        assert flat.shape == (flat_size(),) and flat.dtype == np.float32
        assert np.array_equal(flat[: obs["grid"].size], obs["grid"].ravel())
    assert shapes == {(PLANES, *GRID_SIZE)}


def test_parallel_state_is_the_robots_full_view() -> None:
    env = parallel_env(layout="practice")
    obs, _ = env.reset(seed=0)
    state = env.state()
    assert env.state_space.contains(state)
    assert np.array_equal(state[: obs["robot"]["grid"].size], obs["robot"]["grid"].ravel())


def test_reset_options_choose_the_layout_and_the_human() -> None:
    env = RobotEnv(layout="island_1")
    _, info = env.reset(seed=0, options={"layout": "practice"})
    assert info["layout"] == "practice" and env.layout.name == "practice"
    _, info = env.reset(seed=0)
    assert info["layout"] == "island_1"  # an option holds for its episode only
    _, info = env.reset(seed=0, options={"human": "epsilon", "human_params": {"epsilon": 0.5}})
    assert info["human"] == "epsilon(epsilon=0.5)"
    with pytest.raises(ValueError, match="no parameter"):
        env.reset(seed=0, options={"human": "epsilon", "human_params": {"tau": 1}})
    with pytest.warns(UserWarning, match="unknown reset option"):
        parallel_env().reset(seed=0, options={"human": "epsilon"})


def test_a_population_draws_a_person_per_episode_from_the_seed() -> None:
    people = Population("epsilon", (Trait("epsilon", 0.3, 0.2),))
    env = RobotEnv(layout="practice", human=people)
    labels = [env.reset(seed=s)[1]["human"] for s in range(6)]
    assert len(set(labels)) > 1
    assert labels == [RobotEnv(layout="practice", human=people).reset(seed=s)[1]["human"] for s in range(6)]


def test_render_modes() -> None:
    env = RobotEnv(layout="island_1", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    layout = env.layout
    assert frame.shape == (layout.height * CELL, layout.width * CELL, 3) and frame.dtype == np.uint8
    view = env._episode.kitchen.knowledge.fov.view(env._episode.state.human.pos, env._episode.state.human.facing)
    state = env._episode.state
    floor = [p for p in layout.floor if p not in (state.human.pos, state.robot.pos)]
    colours = {bool(view[y, x]): tuple(frame[y * CELL + CELL // 2, x * CELL + 3]) for x, y in floor}
    assert len(colours) == 2 and colours[True] != colours[False]  # the FOV is tinted
    text = RobotEnv(layout="practice", render_mode="ansi")
    text.reset(seed=0)
    picture = text.render()
    grid = picture.splitlines()[: text.layout.height]
    assert "".join(grid).count("H") == 1 and "".join(grid).count("R") == 1 and "served 0/" in picture
    penv = parallel_env(layout="island_1", render_mode="rgb_array")
    penv.reset(seed=0)
    assert penv.render().shape == frame.shape
    assert RobotEnv(layout="practice").render() is None  # no render_mode: nothing (with a warning)


def test_record_video_writes_a_file(tmp_path) -> None:
    pytest.importorskip("moviepy")
    env = gymnasium.wrappers.RecordVideo(
        gymnasium.make(ENV_ID, layout="practice", render_mode="rgb_array", horizon=20), str(tmp_path)
    )
    env.reset(seed=0)
    done = False
    while not done:
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    assert list(tmp_path.glob("*.mp4"))
