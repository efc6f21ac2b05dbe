"""`greedy`: advances the task by the human model's own greedy rules with perfect knowledge,
ignoring where the human is heading (it only avoids duplicating what the human carries)."""

from __future__ import annotations

from typing import Any

import numpy as np

from steakhouse.agents.base import Budget, Decision
from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import choose_subtask
from steakhouse.domain import subtasks
from steakhouse.domain.rules import Event
from steakhouse.domain.state import ROBOT, WorldState


class GreedyRobot:
    name = "greedy"

    def __init__(self, kitchen: Kitchen) -> None:
        self.kitchen = kitchen

    def initial_memory(self, state: WorldState) -> str | None:
        return None  # the current subtask

    def decide(
        self,
        state: WorldState,
        memory: Any,
        events: tuple[Event, ...],
        rng: np.random.Generator,
        budget: Budget | None = None,
    ) -> Decision:
        k = self.kitchen
        world = k.knowledge.statuses(state)
        name = choose_subtask(k, world, state.robot.holding, state.human.holding or "nothing", memory)
        action = subtasks.next_action(k.layout, k.paths, state, ROBOT, name, rng)
        return Decision(action, name, {"subtask": name})
