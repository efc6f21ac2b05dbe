"""The simulated human: the greedy, myopic model of the original study, acting on its own KB.

With empty hands, in order: keep chopping or washing if that was the current subtask; pick up
meat if a grill is empty (per KB) and the robot is not holding meat; an onion if a board is empty
and the robot holds none; a plate if a sink is empty and the robot holds none; chop an onion
waiting on a board; wash a dirty plate in the sink; take the clean plate from the sink when a
steak is on the grill; otherwise fetch a plate. Holding something, it carries it where it goes (subtasks.CARRY), unless its KB
says that station is taken (or, with a clean plate, that no steak is on the grill), in which case
it sets the object down on the nearest counter rather than block the station. It walks
shortest paths with seeded random tie-breaks.

Difference from the original, on purpose: setting a carried object down on a counter when its
station is known to be taken. The original's human stood in front of the station until it freed,
which deadlocks two agents whenever a station has a single access tile.

This is the environment-side human. The robot's *model* of the human (agents/belief.py) uses
the same rules and the same perception code, but is a separate object with its own KB estimate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.rules import Event
from steakhouse.domain.state import HUMAN, Action, WorldState
from steakhouse.perception.knowledge import KnowledgeBase


@dataclass(frozen=True, slots=True)
class HumanMind:
    kb: KnowledgeBase
    subtask: str | None = None


def choose_subtask(
    kitchen: Kitchen, kb_values: tuple[str, ...], holding: str | None, partner_holding: str, current: str | None
) -> str:
    """The greedy rule, given KB statuses (KnowledgeModel.vars order) and what the partner holds
    per that KB ("nothing" or an object)."""
    status: dict[str, list[str]] = {"grill": [], "board": [], "sink": []}
    for var, value in zip(kitchen.knowledge.vars, kb_values, strict=True):
        if var.kind in status:
            status[var.kind].append(value)
    if holding is not None:
        # Carrying an ingredient or dirty plate to a station known to be taken: set it down on a
        # counter instead of standing in front of the station (what participants do by interrupt).
        station = _LOADS.get(holding)
        if station is not None and "empty" not in status[station]:
            return "place_on_counter"
        if holding == tiles.CLEAN_PLATE and all(v == "empty" for v in status["grill"]):
            return "place_on_counter"  # no steak coming: don't block the grill waiting for one
        return subtasks.CARRY[holding]
    boards_onion = any(v.startswith("onion") for v in status["board"])
    sinks_dirty = any(v.startswith("dirty") for v in status["sink"])
    if (current == "chop_onion" and boards_onion) or (current == "wash_plate" and sinks_dirty):
        return current
    if "empty" in status["grill"] and partner_holding != tiles.MEAT:
        return "pickup_meat"
    if "empty" in status["board"] and partner_holding != tiles.ONION:
        return "pickup_onion"
    if "empty" in status["sink"] and partner_holding != tiles.DIRTY_PLATE:
        return "pickup_plate"
    if boards_onion:
        return "chop_onion"
    if sinks_dirty:
        return "wash_plate"
    steak_coming = any(v != "empty" for v in status["grill"])
    if "clean" in status["sink"] and steak_coming:
        return "pickup_clean_plate"
    return "pickup_plate"


_LOADS = {tiles.MEAT: "grill", tiles.ONION: "board", tiles.DIRTY_PLATE: "sink"}


class GreedyHuman:
    """Environment-side simulated human. `perfect_perception` makes its KB equal the world."""

    def __init__(self, kitchen: Kitchen, perfect_perception: bool = False) -> None:
        self.kitchen = kitchen
        self.perfect = perfect_perception
        self._robot_var = len(kitchen.knowledge.vars) - 1  # robot_holding is last

    def initial(self, state: WorldState) -> HumanMind:
        return HumanMind(self.kitchen.knowledge.initial(state))

    def choose(self, mind: HumanMind, state: WorldState) -> str:
        values = mind.kb.values
        return choose_subtask(self.kitchen, values, state.human.holding, values[self._robot_var], mind.subtask)

    def act(self, mind: HumanMind, state: WorldState, rng: np.random.Generator) -> tuple[Action, HumanMind]:
        name = self.choose(mind, state)
        k = self.kitchen
        action = subtasks.next_action(k.layout, k.paths, state, HUMAN, name, rng)
        return action, replace(mind, subtask=name)

    def observe(self, mind: HumanMind, state: WorldState, events: tuple[Event, ...]) -> HumanMind:
        """Update the KB from the state after a step (and the human's own interactions)."""
        km = self.kitchen.knowledge
        kb = km.perfect(state) if self.perfect else km.update(mind.kb, state, events)
        return replace(mind, kb=kb)
