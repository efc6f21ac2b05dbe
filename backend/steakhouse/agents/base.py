"""The robot policy interface: a pure decision function over an explicit memory.

`decide(state, memory, events, rng, budget)` takes the observed world right after the last step
(and that step's events), the policy's memory from the previous decision (belief over the
human's subtask, the modelled human KB, ...), a seeded RNG and a budget, and returns a Decision:
the action, the new memory, and diagnostics for the log. Nothing is hidden in the policy object
but static, shareable tables, so a decision can run in any worker process and replay exactly.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from steakhouse.domain.rules import Event
from steakhouse.domain.state import Action, WorldState


@dataclass(frozen=True)
class Budget:
    """Limits for one decision. `clock` is injected by the caller (server or benchmark): the engine
    never reads the wall clock itself. Without a clock only `max_rollouts` limits the work, which
    keeps simulations deterministic."""

    seconds: float | None = None
    clock: Callable[[], float] | None = None
    max_rollouts: int | None = None

    def deadline(self) -> Callable[[], bool]:
        if self.seconds is None or self.clock is None:
            return lambda: False
        clock, end = self.clock, self.clock() + self.seconds
        return lambda: clock() >= end


@dataclass(frozen=True)
class Decision:
    action: Action
    memory: Any
    info: dict[str, Any] = field(default_factory=dict)


class RobotPolicy(Protocol):
    name: str

    def initial_memory(self, state: WorldState) -> Any: ...

    def decide(
        self,
        state: WorldState,
        memory: Any,
        events: tuple[Event, ...],
        rng: np.random.Generator,
        budget: Budget | None = None,
    ) -> Decision: ...
