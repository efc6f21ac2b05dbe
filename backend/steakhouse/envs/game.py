"""The episode both environments adapt: a kitchen, its world state and the human's KB, advanced
one joint action at a time by the engine's tick core (sim/tick.py, as episodes, the server's
trials and replay are). Options are checked here, once."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.domain.layout import Layout, resolve_layout
from steakhouse.domain.rules import Event
from steakhouse.domain.state import Action, initial_state
from steakhouse.envs.masks import action_mask
from steakhouse.envs.observation import GRID_SIZE, check_grid_size
from steakhouse.envs.reward import check_reward, team_reward
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.tick import Tick, advance

AGENTS = ("human", "robot")  # index = HUMAN, ROBOT
LayoutArg = str | Layout | Sequence[str | Layout]


@dataclass(frozen=True, slots=True)
class Options:
    """What an environment is made with (shared by ParallelEnv and RobotEnv)."""

    layouts: tuple[Layout, ...]  # one, or several: each episode draws one (seeded)
    horizon: int | None  # None: each layout's own
    fov: FovConfig
    kb_delay: int
    reward: str
    step_cost: float
    shaping_gamma: float
    grid_size: tuple[int, int]
    flatten: bool
    layouts_dir: Path | None

    @classmethod
    def make(
        cls,
        layout: LayoutArg = "island_1",
        *,
        horizon: int | None = None,
        fov_degrees: float = 120.0,
        fov_range: float | None = None,
        occlusion: bool = False,
        kb_delay: int = 3,
        reward: str = "time",
        step_cost: float | None = None,
        shaping_gamma: float = 0.99,
        grid_size: tuple[int, int] = GRID_SIZE,
        flatten: bool = False,
        layouts_dir: str | Path | None = None,
    ) -> Options:
        folder = None if layouts_dir is None else Path(layouts_dir)
        names = [layout] if isinstance(layout, str | Layout) else list(layout)
        if not names:
            raise ValueError("layout: give a layout name, a path, a Layout, or a non-empty list of them")
        layouts = tuple(resolve(one, folder) for one in names)
        if horizon is not None and (isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1):
            raise ValueError(f"horizon must be a positive integer, got {horizon!r}")
        reward, cost, gamma = check_reward(reward, step_cost, shaping_gamma)
        fov = FovConfig(degrees=float(fov_degrees), range=fov_range, occlusion=bool(occlusion))
        if isinstance(kb_delay, bool) or not isinstance(kb_delay, int) or kb_delay < 1:
            raise ValueError(f"kb_delay must be an integer >= 1, got {kb_delay!r}")
        size = GRID_SIZE
        for one in layouts:
            size = check_grid_size(grid_size, one)
        return cls(layouts, horizon, fov, kb_delay, reward, cost, gamma, size, bool(flatten), folder)

    @property
    def layout(self) -> Layout:
        """The first (or only) layout."""
        return self.layouts[0]

    def horizon_of(self, layout: Layout) -> int:
        return layout.horizon if self.horizon is None else self.horizon

    def kitchen(self, layout: Layout | None = None) -> Kitchen:
        return kitchen(layout or self.layout, self.fov, self.kb_delay)

    def pick_layout(self, rng: np.random.Generator, options: Mapping[str, Any]) -> Layout:
        """This episode's layout: reset(options={"layout": ...}) if given, else one of the
        env's layouts (the only one, or a seeded draw among several)."""
        if "layout" in options:
            chosen = resolve(options["layout"], self.layouts_dir)
            check_grid_size(self.grid_size, chosen)
            return chosen
        return self.layouts[int(rng.integers(len(self.layouts)))] if len(self.layouts) > 1 else self.layout


def resolve(layout: Any, folder: Path | None) -> Layout:
    if isinstance(layout, Layout):
        return layout
    if not isinstance(layout, str):
        raise ValueError(f"layout must be a name, a path or a Layout, got {layout!r}")
    return resolve_layout(layout, folder)


def check_reset_options(
    options: Mapping[str, Any] | None, allowed: tuple[str, ...], *, strict: bool = True
) -> Mapping[str, Any]:
    """The reset options, with a clear error for a key the env does not know (`strict`), or a
    warning and the key ignored (PettingZoo's parallel_api_test resets with made-up options)."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict, got {options!r}")
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        message = f"unknown reset option(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(allowed)}"
        if strict:
            raise ValueError(message)
        gymnasium.logger.warn(message + " (ignored)")
    return {k: v for k, v in options.items() if k in allowed}


class Episode:
    """The world and the human's knowledge of it, from the start of an episode to its end, and
    the episode's running statistics. `kitchen` is the human's (its FOV and KB delay: what it
    perceives; for most humans the robot's kitchen itself)."""

    def __init__(self, k: Kitchen, horizon: int, options: Options, *, perfect_human: bool = False) -> None:
        self.kitchen, self.horizon, self.options, self.perfect_human = k, horizon, options, perfect_human
        self.layout = k.layout
        self.state = initial_state(k.layout)
        self.kb = k.knowledge.initial(self.state)
        self.events: tuple[Event, ...] = ()
        self.kb_gap_total = 0
        self.interruptions = 0
        self.episode_return = 0.0

    @property
    def terminated(self) -> bool:
        return self.state.done

    @property
    def truncated(self) -> bool:
        return not self.state.done and self.state.tick >= self.horizon

    @property
    def over(self) -> bool:
        return self.terminated or self.truncated

    def advance(
        self, human: Action, robot: Action, *, human_subtask: str | None = None, interrupt: bool = False
    ) -> tuple[Tick, float]:
        """One tick of the game through the tick core (sim/tick.py); keeps the new state and KB.
        `human_subtask` / `interrupt`: what the simulated human pursues, for the tick's record.
        Returns the tick and the team's reward for it (envs/reward.py)."""
        before = self.state
        tick = advance(
            self.kitchen,
            self.state,
            self.kb,
            (human, robot),
            human_subtask=human_subtask,
            interrupt=interrupt,
            perfect_kb=self.perfect_human,
        )
        self.state, self.kb, self.events = tick.state, tick.kb, tick.events
        o = self.options
        reward = team_reward(self.layout, before, self.state, o.reward, o.step_cost, o.shaping_gamma)
        self.kb_gap_total += tick.kb_gap
        self.interruptions += int(tick.interrupt)
        self.episode_return += reward
        return tick, reward

    def info(self, tick: Tick | None, who: int) -> dict[str, Any]:
        """Diagnostics from the tick just taken (None at the start, where the KB equals the
        world), the same keys at reset and at every step; `who` is the agent whose action mask
        it carries. The last step of an episode adds "episode_stats"."""
        human = self.state.human
        in_view = self.kitchen.knowledge.fov.visible(human.pos, human.facing, self.state.robot.pos)
        info: dict[str, Any] = {
            "layout": self.layout.name,
            "tick": self.state.tick,
            "delivered": self.state.delivered,
            "orders_left": self.state.orders_left,
            "kb_gap": 0 if tick is None else tick.kb_gap,
            "robot_in_view": bool(in_view if tick is None else tick.robot_in_view),
            "action_mask": self.action_mask(who),
        }
        if tick is not None and self.over:
            info["episode_stats"] = self.stats()
        return info

    def action_mask(self, who: int) -> np.ndarray:
        return action_mask(self.layout, self.state, who)

    def stats(self) -> dict[str, Any]:
        """End-of-episode statistics (as `steakhouse simulate` reports them). Not under
        info["episode"]: gymnasium's RecordEpisodeStatistics and SB3's Monitor write that key."""
        ticks = self.state.tick
        return {
            "layout": self.layout.name,
            "ticks": ticks,
            "completed": self.state.done,
            "delivered": self.state.delivered,
            "orders": self.state.orders,
            "kb_gap_mean": self.kb_gap_total / ticks if ticks else 0.0,
            "interruptions": self.interruptions,
            "return": self.episode_return,
        }


def parse_action(value: Any, who: str) -> Action:
    """An action index (0-5, Action order) as given to step(); anything else is a clear error."""
    try:
        index = int(value)
    except (TypeError, ValueError):
        raise ValueError(f"{who}: action must be an integer 0-5, got {value!r}") from None
    if index != value or not 0 <= index < len(Action):
        raise ValueError(f"{who}: action must be an integer 0-5, got {value!r}")
    return Action(index)
