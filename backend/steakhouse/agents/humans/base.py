"""What every simulated human offers the episode loop, and the parameters a model declares.

A simulated human is the environment-side person (pomdp-py's "true" agent), not the robot's model
of it (agents/belief.py, the planners' rollouts keep using GreedyHuman as they are). Its interface
is GreedyHuman's: `initial(state)` gives its mind (a HumanMind or a subclass: its KB, subtask, ...),
`act(mind, state, rng)` its action and next mind at a tick, drawing only from `rng`; `kitchen` is
the kitchen it perceives with (its FOV and KB delay, which the episode's KB update uses) and
`perfect` whether it perceives everything.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import HumanMind
from steakhouse.domain.state import Action, WorldState


class SimulatedHuman(Protocol):
    kitchen: Kitchen
    perfect: bool

    def initial(self, state: WorldState) -> HumanMind: ...

    def act(self, mind: HumanMind, state: WorldState, rng: np.random.Generator) -> tuple[Action, HumanMind]: ...


@dataclass(frozen=True)
class Param:
    """One parameter of a model: its type, bounds (inclusive), the value that makes the model the
    greedy human (None: no such value), and whether None ("never", written inf) is allowed."""

    kind: type  # int or float
    low: float
    high: float
    default: float | None
    greedy_value: float | None
    help: str
    allow_none: bool = False

    def check(self, model: str, key: str, value: Any) -> float | None:
        """The value as the model stores it, or ValueError saying what is wrong."""
        if value is None or (isinstance(value, str) and value.strip().lower() in ("inf", "none", "never")):
            if self.allow_none:
                return None
            raise ValueError(f"human {model!r}: {key} must be a number, got {value!r}")
        if isinstance(value, float) and value == float("inf") and self.allow_none:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise ValueError(f"human {model!r}: {key} must be a number, got {value!r}")
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"human {model!r}: {key} must be a number, got {value!r}") from None
        if self.kind is int:
            if number != int(number):
                raise ValueError(f"human {model!r}: {key} must be a whole number, got {value!r}")
            number = int(number)
        if not self.low <= number <= self.high or number != number:
            raise ValueError(f"human {model!r}: {key} must be in [{self.low:g}, {self.high:g}], got {value!r}")
        return number


# A model's factory: (the robot's kitchen, validated params, perfect perception) -> human.
Factory = Callable[[Kitchen, dict[str, Any], bool], SimulatedHuman]


def noise_rng(rng: np.random.Generator) -> np.random.Generator:
    """A child stream of the tick's generator for a model's own draws (its deviations).

    Spawning leaves `rng`'s own draws untouched, so the path tie-breaks after a model's choice are
    the greedy human's, and a model that does not deviate replays the greedy episode bit for bit.
    """
    return rng.spawn(1)[0]
