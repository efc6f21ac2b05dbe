"""The kitchen as a PettingZoo ParallelEnv: the human and the robot act at once."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from steakhouse.domain.layout import Layout
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import ACTIONS, HUMAN, ROBOT
from steakhouse.envs.game import AGENTS, Episode, LayoutArg, Options, check_reset_options, parse_action
from steakhouse.envs.observation import ObservationEncoder, flat_size, flatten_observation, observation_space
from steakhouse.envs.robot import RENDER_MODES, render_episode

Obs = Any  # a dict of arrays (observation.py), or one vector with flatten=True
_SEEDS = 2**32
RESET_OPTIONS = ("layout",)


class SteakhouseParallelEnv(ParallelEnv[str, Obs, int]):
    """## Description

    The Steakhouse kitchen of the FOV-aware planning study: two agents, `"human"` and `"robot"`,
    cook and serve steak dishes (meat grilled, onion chopped to garnish, plate washed, steak
    plated, garnish added, dish served) on one layout. Both act at every tick; the engine's
    rules resolve the joint action (sim/tick.py, the tick core the studies also run on). The
    human's knowledge base (what it has acknowledged seeing, with the KB delay) is tracked as in
    the study and reported in `infos`.

    ## Observation

    A `Dict` of float32 arrays in [0, 1] (steakhouse/envs/observation.py has the exact layout),
    the same shape on every layout (padded to `grid_size`, default 11 x 15, plane 0 saying which
    tiles are real): `grid` (24, 11, 15) feature planes, `agents` (2, 12) for this agent and the
    partner, `progress` (2,) time and dishes; `flatten=True` gives one float32 vector. The
    human's observation is masked by its field of view: it sees the kitchen's fixed layout, but
    objects, station contents and the robot only where its FOV reaches now. The robot sees
    everything, including the human's FOV. `state()` is the global state (the robot's full
    view, flattened) in `state_space`.

    ## Actions

    `Discrete(6)` per agent: 0 up, 1 down, 2 left, 3 right, 4 stay, 5 interact (the engine's
    `Action` order). Moving turns the agent; a blocked move only turns it.
    `infos[agent]["action_mask"]` and `action_mask(agent)` say which actions can do anything now.

    ## Rewards

    Shared, chosen by `reward` (envs/reward.py): "time" (default) +1 per dish served minus
    `step_cost` (0.01) a tick; "shaped" adds potential-based progress shaping; "dishes" +1 per
    dish (the original, step cost 0).

    ## Episode end

    Terminated when all of the layout's orders are served; truncated at `horizon` ticks (the
    layout's own horizon by default). Both agents end together; `agents` is then empty, and the
    last infos carry `episode_stats`.

    ## Arguments

    `layout` (a name from layouts/, a path, a Layout, or a list of them: each episode draws
    one), `horizon`, `fov_degrees`, `fov_range`, `occlusion`, `kb_delay`, `reward`,
    `step_cost`, `shaping_gamma`, `grid_size`, `flatten`, `layouts_dir`, `render_mode`
    ("rgb_array" or "ansi"). `reset(options={"layout": ...})` sets that episode's layout; other
    keys are ignored with a warning (PettingZoo's API test resets with made-up options).

    ## Seeding

    The env draws one thing at random: the layout of an episode when it has several. The draw
    comes from the episode's seed (`reset(seed=s)`, or the next seed of the env's seeded
    generator), so equal seeds and equal actions give equal episodes.
    """

    metadata = {  # noqa: RUF012 (as PettingZoo declares it)
        "name": "steakhouse_v0",
        "render_modes": RENDER_MODES,
        "render_fps": 5,
        "is_parallelizable": True,
    }

    def __init__(self, layout: LayoutArg = "island_1", *, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode {render_mode!r} is not supported; use one of {RENDER_MODES} or None")
        self.options = Options.make(layout, **options)
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.render_mode = render_mode
        self._kitchen = self.options.kitchen()
        self._obs_space = observation_space(self.options.grid_size, flatten=self.options.flatten)
        self._act_space = spaces.Discrete(len(ACTIONS))
        self.state_space = spaces.Box(0.0, 1.0, (flat_size(self.options.grid_size),), np.float32)
        self._episode: Episode | None = None
        self._encoder: ObservationEncoder | None = None
        self._np_random, _ = seeding.np_random()
        self.episode_seed: int | None = None

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        self._check_agent(agent)
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space[Any]:
        self._check_agent(agent)
        return self._act_space

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Obs], dict]:
        if seed is not None and seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
        opts = check_reset_options(options, RESET_OPTIONS, strict=False)
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        self.episode_seed = seed if seed is not None else int(self._np_random.integers(_SEEDS))
        layout = self.options.pick_layout(make_rng(self.episode_seed, "episode"), opts)
        self._kitchen = self.options.kitchen(layout)
        horizon = self.options.horizon_of(layout)
        self._episode = Episode(self._kitchen, horizon, self.options)
        self._encoder = ObservationEncoder(layout, self._kitchen.knowledge.fov, horizon, self.options.grid_size)
        self.agents = list(self.possible_agents)
        return self._observations(), self._infos(None)

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, Obs], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict]]:
        episode = self._episode
        if episode is None or not self.agents:
            raise RuntimeError("the episode is over (or never started): call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for {missing}; give one for each of {self.agents}")
        tick, reward = episode.advance(parse_action(actions["human"], "human"), parse_action(actions["robot"], "robot"))
        terminated, truncated = episode.terminated, episode.truncated
        agents = self.agents
        obs, infos = self._observations(), self._infos(tick)
        if terminated or truncated:
            self.agents = []
        return (
            obs,
            dict.fromkeys(agents, reward),
            dict.fromkeys(agents, terminated),
            dict.fromkeys(agents, truncated),
            infos,
        )

    def state(self) -> np.ndarray:
        """The global state: the robot's full view of the kitchen, flattened (`state_space`)."""
        if self._episode is None or self._encoder is None:
            raise RuntimeError("call reset() before state()")
        return flatten_observation(self._encoder.encode(self._episode.state, ROBOT))

    def action_mask(self, agent: str) -> np.ndarray:
        """Which of `agent`'s six actions can do anything now (int8; envs/masks.py)."""
        self._check_agent(agent)
        if self._episode is None:
            raise RuntimeError("call reset() before action_mask()")
        return self._episode.action_mask(AGENTS.index(agent))

    def render(self) -> Any:
        if self.render_mode is None or self._episode is None:
            return None
        return render_episode(self._episode, self.render_mode)

    def close(self) -> None:
        self._episode = None

    @property
    def layout(self) -> Layout:
        return self._episode.layout if self._episode is not None else self.options.layout

    def _observations(self) -> dict[str, Obs]:
        assert self._episode is not None and self._encoder is not None
        state = self._episode.state
        out = {"human": self._encoder.encode(state, HUMAN), "robot": self._encoder.encode(state, ROBOT)}
        if self.options.flatten:
            return {agent: flatten_observation(obs) for agent, obs in out.items()}
        return out

    def _infos(self, tick: Any) -> dict[str, dict]:
        assert self._episode is not None
        return {agent: self._episode.info(tick, who) | {"seed": self.episode_seed} for who, agent in enumerate(AGENTS)}

    def _check_agent(self, agent: str) -> None:
        if agent not in AGENTS:
            raise KeyError(f"no agent {agent!r}; the agents are {list(AGENTS)}")


def parallel_env(layout: LayoutArg = "island_1", **options: Any) -> SteakhouseParallelEnv:
    """The Steakhouse kitchen as a PettingZoo ParallelEnv (see SteakhouseParallelEnv)."""
    return SteakhouseParallelEnv(layout, **options)
