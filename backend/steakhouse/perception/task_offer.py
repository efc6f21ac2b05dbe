"""The tasks the participant is offered, from what they know, and what they are told when a task
turns out impossible on arrival.

The buttons come from the participant's KB (the stations' last acknowledged status, knowledge.py),
never from the hidden world: offering "Put meat on the grill" exactly when the grill is free
would tell them about a grill they cannot see. A station task is left out while the KB says it
cannot be done there (the grill is known to be busy: no "Put meat on the grill"); dispenser
pickups and putting something down are always offered, so there is always a choice. A task
chosen on stale knowledge can still fail on arrival, the moment the paper studies; the message
then says what the participant now sees at the station in front of them (it is in their view).
"""

from __future__ import annotations

from collections.abc import Callable

from steakhouse.domain import subtasks
from steakhouse.domain.state import WorldState
from steakhouse.perception.knowledge import KnowledgeBase, KnowledgeModel


def _empty(status: str) -> bool:
    return status == "empty"


# Station tasks and the station statuses (per the KB) in which they can be done. Taking the steak
# is offered while it cooks too: waiting at the grill with a clean plate is a sensible plan.
DOABLE: dict[str, tuple[str, Callable[[str], bool]]] = {
    "place_meat": ("grill", _empty),
    "place_onion": ("board", _empty),
    "place_plate": ("sink", _empty),
    "pickup_steak": ("grill", lambda s: s in ("cooking", "ready")),
    "pickup_garnish": ("board", lambda s: s == "garnish"),
    "chop_onion": ("board", lambda s: s.startswith("onion")),
    "wash_plate": ("sink", lambda s: s.startswith("dirty")),
    "pickup_clean_plate": ("sink", lambda s: s == "clean"),
}


def offered(model: KnowledgeModel, kb: KnowledgeBase, holding: str | None) -> list[str]:
    """The subtasks for the participant's buttons: startable with what they hold, and not known
    (by their KB) to be impossible at every station of the kind."""
    names = subtasks.available(holding)
    by_kind: dict[str, list[str]] = {}
    for var, value in zip(model.vars, kb.values, strict=True):
        by_kind.setdefault(var.kind, []).append(value)
    out = []
    for name in names:
        rule = DOABLE.get(name)
        if rule is None or any(rule[1](status) for status in by_kind.get(rule[0], ())):
            out.append(name)
    return out


# What the participant sees at the station when a task fails there, by task and station status.
_BUSY = {"grill": "The grill is busy.", "board": "The chopping board is taken.", "sink": "The sink is in use."}
_WHY: dict[str, Callable[[str], str]] = {
    "place_meat": lambda s: _BUSY["grill"],
    "place_onion": lambda s: _BUSY["board"],
    "place_plate": lambda s: _BUSY["sink"],
    "pickup_steak": lambda s: "The steak is not cooked yet." if s == "cooking" else "There is no steak on the grill.",
    "pickup_garnish": lambda s: (
        "The onion is not chopped yet." if s.startswith("onion") else "There is no garnish on the board."
    ),
    "chop_onion": lambda s: "The onion is already chopped." if s == "garnish" else "There is no onion on the board.",
    "wash_plate": lambda s: "The plate is already clean." if s == "clean" else "There is no dirty plate in the sink.",
    "pickup_clean_plate": lambda s: (
        "The plate is not washed yet." if s.startswith("dirty") else "There is no clean plate in the sink."
    ),
}


def failure_message(model: KnowledgeModel, state: WorldState, name: str) -> str:
    """Why `name` just failed, from the station the participant faces (inside their view)."""
    human = state.human
    faced = (human.pos[0] + human.facing[0], human.pos[1] + human.facing[1])
    statuses = model.statuses(state)
    status = next((statuses[i] for i, v in enumerate(model.vars) if v.pos == faced), None)
    if name == "place_on_counter":
        return "That counter is taken."
    if status is None or name not in _WHY:
        return "That cannot be done here right now."
    return _WHY[name](status)
