"""The episode both environments adapt: a kitchen, its world state and the human's KB, advanced
one joint action at a time by the engine's tick core (sim/tick.py, as episodes, the server's
trials and replay are). Options are checked here, once."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.domain.layout import Layout, resolve_layout
from steakhouse.domain.rules import Event
from steakhouse.domain.state import Action, WorldState, initial_state
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.tick import Tick, advance

AGENTS = ("human", "robot")  # index = HUMAN, ROBOT


@dataclass(frozen=True, slots=True)
class Options:
    """What an environment is made with (shared by ParallelEnv and RobotEnv)."""

    layout: Layout
    horizon: int
    fov: FovConfig
    kb_delay: int
    step_cost: float

    @classmethod
    def make(
        cls,
        layout: str | Layout = "island_1",
        *,
        horizon: int | None = None,
        fov_degrees: float = 120.0,
        fov_range: float | None = None,
        occlusion: bool = False,
        kb_delay: int = 3,
        step_cost: float = 0.0,
        layouts_dir: str | Path | None = None,
    ) -> Options:
        resolved = layout if isinstance(layout, Layout) else resolve_layout(layout, _dir(layouts_dir))
        horizon = resolved.horizon if horizon is None else horizon
        if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1:
            raise ValueError(f"horizon must be a positive integer, got {horizon!r}")
        if step_cost < 0:
            raise ValueError(f"step_cost must be >= 0, got {step_cost!r}")
        fov = FovConfig(degrees=float(fov_degrees), range=fov_range, occlusion=bool(occlusion))
        if kb_delay < 1:
            raise ValueError(f"kb_delay must be >= 1, got {kb_delay!r}")
        return cls(resolved, horizon, fov, int(kb_delay), float(step_cost))

    def kitchen(self) -> Kitchen:
        return kitchen(self.layout, self.fov, self.kb_delay)


def _dir(path: str | Path | None) -> Path | None:
    return None if path is None else Path(path)


class Episode:
    """The world and the human's knowledge of it, from the start of an episode to its end."""

    def __init__(self, k: Kitchen, horizon: int, *, perfect_human: bool = False) -> None:
        self.kitchen, self.horizon, self.perfect_human = k, horizon, perfect_human
        self.state = initial_state(k.layout)
        self.kb = k.knowledge.initial(self.state)
        self.events: tuple[Event, ...] = ()

    @property
    def terminated(self) -> bool:
        return self.state.done

    @property
    def truncated(self) -> bool:
        return not self.state.done and self.state.tick >= self.horizon

    def advance(
        self, human: Action, robot: Action, *, human_subtask: str | None = None, interrupt: bool = False
    ) -> Tick:
        """One tick of the game through the tick core (sim/tick.py); keeps the new state and KB.
        `human_subtask` / `interrupt`: what the simulated human pursues, for the tick's record."""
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
        return tick

    def reward(self, before: WorldState, step_cost: float) -> float:
        """The team's reward for the tick that led from `before` here: one per dish served,
        less the step cost."""
        return float(self.state.delivered - before.delivered) - step_cost

    def info(self, tick: Tick | None) -> dict[str, Any]:
        """Diagnostics shared by both agents (the same in both environments) from the tick just
        taken (None at the start, where the KB equals the world)."""
        human = self.state.human
        in_view = self.kitchen.knowledge.fov.visible(human.pos, human.facing, self.state.robot.pos)
        return {
            "tick": self.state.tick,
            "delivered": self.state.delivered,
            "orders_left": self.state.orders_left,
            "kb_gap": 0 if tick is None else tick.kb_gap,
            "robot_in_view": bool(in_view if tick is None else tick.robot_in_view),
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
