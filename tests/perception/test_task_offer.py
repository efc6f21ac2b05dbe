"""The participant's task buttons come from their KB, never the hidden world; a task that fails
on arrival is explained by what the participant now sees at the station."""

from __future__ import annotations

from dataclasses import replace

from steakhouse.agents.context import kitchen
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import AgentState, initial_state
from steakhouse.perception.knowledge import KnowledgeBase
from steakhouse.perception.task_offer import failure_message, offered

K = kitchen(resolve_layout("practice"))  # one grill at (8, 3), one board, one sink
MODEL = K.knowledge


def _kb(**kinds: str) -> KnowledgeBase:
    """A KB whose stations of each given kind hold that status (others: empty)."""
    values = tuple(kinds.get(v.kind, "empty" if v.kind != "robot" else "nothing") for v in MODEL.vars)
    n = len(values)
    return KnowledgeBase(values, (None,) * n, (0,) * n)


def test_known_busy_grill_is_not_offered() -> None:
    assert offered(MODEL, _kb(grill="cooking"), "meat") == ["place_on_counter"]
    assert offered(MODEL, _kb(), "meat") == ["place_meat", "place_on_counter"]


def test_offer_follows_the_kb_not_the_world() -> None:
    # The world's grill is cooking, but the participant has not seen it: the KB says empty.
    assert offered(MODEL, _kb(grill="empty"), "meat") == ["place_meat", "place_on_counter"]
    # Different hidden worlds, one KB: one offer (the function is given no world at all).
    assert offered(MODEL, _kb(sink="dirty:0"), None) == offered(MODEL, _kb(sink="dirty:0"), None)


def test_empty_handed_station_tasks_need_the_station_ready() -> None:
    names = offered(MODEL, _kb(), None)
    assert {"pickup_meat", "pickup_onion", "pickup_plate"} <= set(names)
    assert not {"chop_onion", "wash_plate", "pickup_clean_plate"} & set(names)
    names = offered(MODEL, _kb(board="onion:1", sink="clean"), None)
    assert {"chop_onion", "pickup_clean_plate"} <= set(names) and "wash_plate" not in names


def test_waiting_for_the_steak_is_offered() -> None:
    assert "pickup_steak" in offered(MODEL, _kb(grill="cooking"), "clean_plate")
    assert "pickup_steak" not in offered(MODEL, _kb(grill="empty"), "clean_plate")


def test_failure_says_what_the_station_shows() -> None:
    state = initial_state(K.layout)
    facing_grill = state.with_agent(0, AgentState((7, 3), (1, 0), "meat"))
    assert failure_message(MODEL, replace(facing_grill, grills=(5,)), "place_meat") == "The grill is busy."
    holding_plate = facing_grill.with_agent(0, AgentState((7, 3), (1, 0), "clean_plate"))
    assert failure_message(MODEL, replace(holding_plate, grills=(5,)), "pickup_steak") == "The steak is not cooked yet."
    assert failure_message(MODEL, holding_plate, "pickup_steak") == "There is no steak on the grill."
