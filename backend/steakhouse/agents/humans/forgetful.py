"""`forgetful` (forget_after): the greedy human whose KB entries fade. An entry that has not been
refreshed for `forget_after` ticks — not in view, and not changed by the human's own hands —
reads "unknown", a status no station ever has: it counts in the KB gap, and the greedy rule treats
it as neither empty nor loaded (no errand for that station until the human sees it again, for
`kb_delay` ticks like any status). Forgetting happens at the human's turn, before it chooses, so
a faded entry shows in the tick's KB from that tick on. `forget_after = inf` (the default
'never') is the greedy human bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import GreedyHuman, HumanMind
from steakhouse.agents.humans.base import Param
from steakhouse.domain.state import Action, WorldState
from steakhouse.perception.knowledge import KnowledgeBase

UNKNOWN = "unknown"
PARAMS = {
    "forget_after": Param(int, 1, 100_000, 20, None, "ticks an unrefreshed KB entry lasts (inf: never)", True),
}


@dataclass(frozen=True, slots=True)
class ForgetfulMind(HumanMind):
    age: tuple[int, ...] = ()  # ticks since each KB entry was last refreshed
    last: tuple[str, ...] = ()  # the KB values the human last acted on


class ForgetfulHuman:
    def __init__(self, kitchen: Kitchen, forget_after: int | None, perfect_perception: bool = False) -> None:
        self.greedy = GreedyHuman(kitchen, perfect_perception=perfect_perception)
        self.kitchen = kitchen
        self.perfect = perfect_perception
        self.forget_after = forget_after

    def initial(self, state: WorldState) -> ForgetfulMind:
        base = self.greedy.initial(state)
        n = len(base.kb.values)
        return ForgetfulMind(base.kb, held=base.held, age=(0,) * n, last=base.kb.values)

    def act(self, mind: HumanMind, state: WorldState, rng: np.random.Generator) -> tuple[Action, HumanMind]:
        assert isinstance(mind, ForgetfulMind)
        kb = mind.kb
        age = tuple(
            0 if seen is not None or value != before else years + 1
            for seen, value, before, years in zip(kb.seen, kb.values, mind.last, mind.age, strict=True)
        )
        limit = self.forget_after
        if limit is not None and any(a >= limit for a in age):
            values = tuple(UNKNOWN if a >= limit else v for v, a in zip(kb.values, age, strict=True))
            kb = KnowledgeBase(values, kb.seen, kb.streak)
        action, after = self.greedy.act(replace(mind, kb=kb, age=age, last=kb.values), state, rng)
        return action, after


def make(kitchen: Kitchen, params: dict[str, Any], perfect: bool) -> ForgetfulHuman:
    return ForgetfulHuman(kitchen, params.get("forget_after"), perfect_perception=perfect)
