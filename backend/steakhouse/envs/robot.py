"""The kitchen as a Gymnasium env for the robot, with the simulated human inside it."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import HumanMind
from steakhouse.agents.humans import HumanSpec, Population, SimulatedHuman, make_human
from steakhouse.domain.layout import Layout
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import ACTIONS, ROBOT
from steakhouse.envs.game import Episode, LayoutArg, Options, check_reset_options, parse_action
from steakhouse.envs.observation import ObservationEncoder, flatten_observation, observation_space
from steakhouse.envs.render import ansi_frame, rgb_frame

Obs = Any  # the arrays of observation.py: a dict ("grid", "agents", "progress"), or one vector (flatten)
HumanArg = str | HumanSpec | Population
_SEEDS = 2**32  # episode seeds drawn after the first reset(seed=...) lie in [0, 2**32)
RESET_OPTIONS = ("layout", "human", "human_params")
RENDER_MODES = ["rgb_array", "ansi"]


def human_spec(human: HumanArg, params: dict[str, Any] | None) -> HumanSpec | Population:
    """A simulated human by name (with `params`), a HumanSpec, or a Population to draw from."""
    if isinstance(human, HumanSpec | Population):
        if params:
            raise ValueError("human_params go with a human model's name, not with a HumanSpec or Population")
        return human
    if not isinstance(human, str):
        raise ValueError(f"human must be a model name, a HumanSpec or a Population, got {human!r}")
    return make_human(human, params)


class RobotEnv(gym.Env[Obs, np.int64]):
    """## Description

    The Steakhouse kitchen of the FOV-aware planning study seen from the robot. The agent is
    the robot; the human is a simulated human (agents/humans/: by default the study's greedy,
    myopic model acting on its own knowledge base, which it updates only from what its field of
    view shows, after the KB delay). Together they cook and serve steak dishes. Each step runs
    one tick of the engine's tick core with the robot's action and the simulated human's.
    Registered as `Steakhouse-v0` (`gymnasium.make("Steakhouse-v0", layout=...)`).

    ## Observation

    A `Dict` of float32 arrays in [0, 1] (steakhouse/envs/observation.py has the exact layout),
    the same shape on every layout (padded to `grid_size`, default 11 x 15, plane 0 saying which
    tiles are real): `grid` (24, 11, 15) feature planes of the whole kitchen, the human's
    current FOV among them; `agents` (2, 12), the robot then the human (facing, what each
    holds); `progress` (2,), time and dishes. `flatten=True` gives one float32 vector instead.
    The human's KB is hidden (the robot must infer what the human knows), but `info` reports
    it for analysis.

    ## Actions

    `Discrete(6)`: 0 up, 1 down, 2 left, 3 right, 4 stay, 5 interact. `action_masks()` (and
    `info["action_mask"]`) say which can do anything now (envs/masks.py), for MaskablePPO.

    ## Rewards

    The team's, chosen by `reward` (envs/reward.py): "time" (default) +1 per dish served minus
    `step_cost` (0.01) a tick, so finishing sooner pays; "shaped" adds potential-based progress
    shaping (`shaping_gamma`, default 0.99); "dishes" +1 per dish (the original, step cost 0).

    ## Episode end

    Terminated when all of the layout's orders are served; truncated at `horizon` ticks (the
    layout's own horizon by default). The last step's `info["episode_stats"]` has the
    episode's ticks, dishes, KB gap mean, interruptions and return.

    ## Info

    The same keys at reset and at every step: `layout`, `tick`, `delivered`, `orders_left`,
    `kb_gap`, `robot_in_view`, `action_mask`, `seed`, `human` (the model's label),
    `human_action`, `human_subtask`, `interrupt` (the human abandoned its subtask at this tick).

    ## Arguments

    `layout` (a name from layouts/, a path, a Layout, or a list of them: each episode draws
    one), `horizon`, `fov_degrees`, `fov_range`, `occlusion`, `kb_delay`, `reward`,
    `step_cost`, `shaping_gamma`, `grid_size`, `flatten`, `layouts_dir`, `human` (a model name
    of agents/humans, a HumanSpec, or a Population to draw a person from each episode),
    `human_params`, `perfect_human` (the human sees everything: the study's baseline model),
    `render_mode` ("rgb_array": the kitchen with the FOV tinted; "ansi": text).
    `reset(options=...)` takes `layout`, `human` and `human_params` for that episode.

    ## Seeding

    `reset(seed=s)` makes the episode's seed `s`: the layout drawn (if several), the person
    drawn (if a Population) and the simulated human's random tie-breaks at tick t
    (`make_rng(s, "human", t)`, as in `steakhouse simulate`) all follow from it. A reset without
    a seed draws the next episode's seed from the env's seeded generator, so a sequence of
    episodes is reproducible from the first seed.
    """

    metadata = {"render_modes": RENDER_MODES, "render_fps": 5}  # noqa: RUF012 (as Gymnasium declares it)

    def __init__(
        self,
        layout: LayoutArg = "island_1",
        *,
        human: HumanArg = "greedy",
        human_params: dict[str, Any] | None = None,
        perfect_human: bool = False,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode {render_mode!r} is not supported; use one of {RENDER_MODES} or None")
        self.options = Options.make(layout, **options)
        self._human = human_spec(human, human_params)
        self._perfect = bool(perfect_human)
        self.observation_space = observation_space(self.options.grid_size, flatten=self.options.flatten)
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.render_mode = render_mode
        self._kitchen = self.options.kitchen()  # the robot's kitchen of the current episode
        self._episode: Episode | None = None
        self._person: SimulatedHuman | None = None
        self._mind: HumanMind | None = None
        self._encoder: ObservationEncoder | None = None
        self._label = ""
        self.episode_seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Obs, dict[str, Any]]:
        if seed is not None and seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
        opts = check_reset_options(options, RESET_OPTIONS)
        super().reset(seed=seed)
        self.episode_seed = seed if seed is not None else int(self.np_random.integers(_SEEDS))
        draws = make_rng(self.episode_seed, "episode")
        layout = self.options.pick_layout(draws, opts)
        spec = self._human
        if "human" in opts or "human_params" in opts:
            spec = human_spec(opts.get("human", "greedy"), opts.get("human_params"))
        person_spec = spec.draw(draws) if isinstance(spec, Population) else spec
        self._kitchen = self.options.kitchen(layout)
        person = person_spec.build(self._kitchen, perfect_perception=self._perfect)
        horizon = self.options.horizon_of(layout)
        episode = Episode(person.kitchen, horizon, self.options, perfect_human=self._perfect)
        self._episode, self._person, self._mind = episode, person, person.initial(episode.state)
        self._encoder = ObservationEncoder(layout, person.kitchen.knowledge.fov, horizon, self.options.grid_size)
        self._label = person_spec.label
        info = episode.info(None, ROBOT) | self._human_info(None, None, False)
        return self._observe(), info

    def step(self, action: Any) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        episode, mind, person = self._episode, self._mind, self._person
        if episode is None or mind is None or person is None or self.episode_seed is None:
            raise RuntimeError("call reset() before step()")
        if episode.over:
            raise RuntimeError("the episode is over: call reset()")
        robot = parse_action(action, "robot")
        before = episode.state
        human, mind = person.act(mind, before, make_rng(self.episode_seed, "human", before.tick))
        tick, reward = episode.advance(human, robot, human_subtask=mind.subtask, interrupt=mind.interrupted)
        self._mind = replace(mind, kb=tick.kb)
        info = episode.info(tick, ROBOT) | self._human_info(human.label, mind.subtask, tick.interrupt)
        return self._observe(), reward, episode.terminated, episode.truncated, info

    def action_masks(self) -> np.ndarray:
        """Which of the six actions can do anything now (bool; envs/masks.py), for MaskablePPO."""
        if self._episode is None:
            raise RuntimeError("call reset() before action_masks()")
        return self._episode.action_mask(ROBOT).astype(bool)

    def render(self) -> Any:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the env with render_mode='rgb_array' or 'ansi'")
            return None
        if self._episode is None:
            raise RuntimeError("call reset() before render()")
        return render_episode(self._episode, self.render_mode)

    @property
    def kitchen(self) -> Kitchen:
        """The robot's kitchen of the current episode (what a planner acting as the robot uses)."""
        return self._kitchen

    @property
    def layout(self) -> Layout:
        return self._episode.layout if self._episode is not None else self.options.layout

    def _observe(self) -> Obs:
        assert self._episode is not None and self._encoder is not None
        obs = self._encoder.encode(self._episode.state, ROBOT)
        return flatten_observation(obs) if self.options.flatten else obs

    def _human_info(self, action: str | None, subtask: str | None, interrupt: bool) -> dict[str, Any]:
        return {
            "seed": self.episode_seed,
            "human": self._label,
            "human_action": action,
            "human_subtask": subtask,
            "interrupt": bool(interrupt),
        }


def render_episode(episode: Episode, mode: str) -> Any:
    """The current frame of `episode` in render mode `mode` (both envs render this way)."""
    human = episode.state.human
    view = episode.kitchen.knowledge.fov.view(human.pos, human.facing)
    if mode == "rgb_array":
        return rgb_frame(episode.layout, episode.state, view)
    return ansi_frame(episode.layout, episode.state, view)
