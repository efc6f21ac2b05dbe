"""The shared shape of the noisy choosers (boltzmann, epsilon): the greedy human who, at the
moments it chooses a subtask anew, sometimes picks another one and then sees it through.

A *choice point* is a tick where the greedy rule would start a subtask other than the one the
human pursues (none yet, the last one finished, or the rule moved on). There the model may
*deviate*: pick another available subtask (domain/subtasks.available for what it holds). A
deviation is kept until the human's own step finishes it (hands changed, a board or sink
emptied), or an interaction at its station changed nothing (the errand was pointless and the
human sees so), or after `DEVIATION_LIMIT` ticks (a person gives up an errand that leads
nowhere, e.g. a station the robot keeps blocking); then the greedy rule takes over again. Between
choice points, and whenever it does not deviate, the human is the greedy one: the same calls on
the same `rng`, so a model that never deviates replays greedy episodes bit for bit (the model's
own draws come from a child stream, base.noise_rng).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import GreedyHuman, HumanMind, subtask_options
from steakhouse.agents.humans.base import noise_rng
from steakhouse.domain import subtasks
from steakhouse.domain.state import Action, WorldState

DEVIATION_LIMIT = 40  # ticks; longer than any walk across the kitchens in layouts/ and generated ones


@dataclass(frozen=True, slots=True)
class DeviatingMind(HumanMind):
    deviation: str | None = None  # the non-greedy subtask being seen through
    deviation_ticks: int = 0  # ticks it has been pursued


class DeviatingHuman:
    """Base of the noisy choosers: subclasses say how to `deviate` at a choice point."""

    def __init__(self, kitchen: Kitchen, perfect_perception: bool = False) -> None:
        self.greedy = GreedyHuman(kitchen, perfect_perception=perfect_perception)
        self.kitchen = kitchen
        self.perfect = perfect_perception

    def deviate(
        self,
        greedy_tier: tuple[str, ...],
        others: list[str],
        mind: HumanMind,
        state: WorldState,
        noise: np.random.Generator,
    ) -> str | None:
        """The subtask picked instead of the greedy one at a choice point (None: the greedy one).
        `greedy_tier` is the greedy rule's equally good choices, `others` every other available one."""
        raise NotImplementedError

    def initial(self, state: WorldState) -> DeviatingMind:
        base = self.greedy.initial(state)
        return DeviatingMind(base.kb, held=base.held)

    def act(self, mind: HumanMind, state: WorldState, rng: np.random.Generator) -> tuple[Action, HumanMind]:
        assert isinstance(mind, DeviatingMind)
        g = self.greedy
        if mind.deviation is not None and not self._over(mind, state):
            action, after = g.pursue(mind, state, mind.deviation, rng)
            return action, replace(_deviating(after), deviation_ticks=mind.deviation_ticks + 1)
        mind = replace(mind, deviation=None, deviation_ticks=0)
        name = g.choose(mind, state, rng)
        choosing = mind.subtask is None or name != mind.subtask or g.finished(mind, state)
        if choosing:
            holding = state.human.holding
            values = mind.kb.values
            tier = subtask_options(self.kitchen, values, holding, values[-1], None)
            others = [s for s in subtasks.available(holding) if s not in tier]
            picked = self.deviate(tier, others, mind, state, noise_rng(rng)) if others else None
            if picked is not None:
                action, after = g.pursue(mind, state, picked, rng)
                return action, replace(_deviating(after), deviation=picked, deviation_ticks=1)
        return g.pursue(mind, state, name, rng)

    def _over(self, mind: DeviatingMind, state: WorldState) -> bool:
        if mind.deviation_ticks >= DEVIATION_LIMIT or self.greedy.finished(mind, state):
            return True
        # An interaction that left the hands as they were ends an errand, except at a board or sink
        # with work left (finished() says when that work is done).
        return mind.interacted and mind.deviation not in ("chop_onion", "wash_plate")


def _deviating(mind: HumanMind) -> DeviatingMind:
    # GreedyHuman.pursue replaces fields of the mind it is given, so the subclass comes back.
    assert isinstance(mind, DeviatingMind)
    return mind
