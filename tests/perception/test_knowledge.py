"""The human's knowledge base, tick by tick, with the paper's delay of 3.

The kitchen is an open room; a human at (3,3) facing up sees the grill (3,0), the board (4,0) and
the sink (5,0); facing down it sees none of them. The robot at (9,5) is outside either cone.

    x 0123456789A
    0 XMOPBWDSXXX
    1 X         X
    2 X         X
    3 X    1    X
    4 X         X
    5 X        2X
    6 XXXXXXXXXXX
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from steakhouse.domain import tiles
from steakhouse.domain.layout import Pos, parse_layout
from steakhouse.domain.rules import Event, step
from steakhouse.domain.state import Action, AgentState, WorldState, initial_state
from steakhouse.perception.fov import FovConfig, fov_table
from steakhouse.perception.knowledge import KnowledgeBase, KnowledgeModel, kb_gap

ROOM = parse_layout(
    {
        "name": "room",
        "grid": "\nXMOPBWDSXXX\nX         X\nX         X\nX    1    X\nX         X\nX        2X\nXXXXXXXXXXX\n",
        "cook_time": 10,
        "chop_time": 2,
        "wash_time": 2,
    }
)
GRILL, BOARD, SINK, ROBOT_VAR = 0, 1, 2, 3  # KnowledgeModel.vars order: grills, boards, sinks, robot
UP, DOWN = (0, -1), (0, 1)
LOOKING = AgentState((3, 3), UP)
AWAY = AgentState((3, 3), DOWN)
ROBOT_HIDDEN = AgentState((9, 5), UP)  # lower right of the human: outside its cone facing up or down


def model(delay: int = 3) -> KnowledgeModel:
    return KnowledgeModel(ROOM, fov_table(ROOM, FovConfig()), delay)


def world(human: AgentState = LOOKING, robot: AgentState = ROBOT_HIDDEN, **fields: object) -> WorldState:
    return replace(initial_state(ROOM), agents=(human, robot), **fields)


def watch(km: KnowledgeModel, kb: KnowledgeBase, state: WorldState, ticks: int) -> list[str]:
    """Observe `state` for `ticks` ticks; the grill's KB value after each."""
    values = []
    for _ in range(ticks):
        kb = km.update(kb, state)
        values.append(kb.values[GRILL])
    return values


def test_layout_of_the_test_is_what_the_docstring_says() -> None:
    km = model()
    assert [v.kind for v in km.vars] == ["grill", "board", "sink", "robot"]
    assert km.in_view(world(), km.vars[GRILL]) and km.in_view(world(), km.vars[BOARD])
    assert not km.in_view(world(human=AWAY), km.vars[GRILL]) and not km.in_view(world(human=AWAY), km.vars[BOARD])
    assert not km.in_view(world(), km.vars[ROBOT_VAR])


def test_kb_starts_equal_to_the_world() -> None:
    km = model()
    kb = km.initial(world())
    assert kb.to_dict(km.vars) == {
        "grill@3,0": "empty",
        "board@4,0": "empty",
        "sink@5,0": "empty",
        "robot_holding": "nothing",
    }
    assert km.gap(kb, world()) == 0


def test_in_view_two_ticks_is_not_known_the_third_is() -> None:
    km = model(3)
    kb = km.initial(world())
    cooking = world(grills=(4,))  # meat the robot put on; status "cooking" however far along
    assert watch(km, kb, cooking, 4) == ["empty", "empty", "cooking", "cooking"]


def test_leaving_the_fov_keeps_the_last_acknowledged_status() -> None:
    km = model(3)
    kb = km.initial(world())
    for _ in range(3):
        kb = km.update(kb, world(grills=(4,)))
    assert kb.values[GRILL] == "cooking"
    ready_unseen = world(human=AWAY, grills=(10,))
    assert watch(km, kb, ready_unseen, 20) == ["cooking"] * 20
    kb = km.update(kb, ready_unseen)
    assert km.gap(kb, ready_unseen) == 1


def test_looking_must_be_consecutive() -> None:
    km = model(3)
    kb = km.initial(world())
    cooking, away = world(grills=(1,)), world(human=AWAY, grills=(1,))
    values = []
    for state in (cooking, cooking, away, cooking, cooking, cooking):
        kb = km.update(kb, state)
        values.append(kb.values[GRILL])
    assert values == ["empty", "empty", "empty", "empty", "empty", "cooking"]


def test_a_change_must_be_watched_for_the_whole_delay() -> None:
    km = model(3)
    kb = km.initial(world())
    seen = []
    # The robot puts an onion on the board, then chops it once while the human is watching.
    for boards in [(0,), (0,), (1,), (1,), (1,), (2,), (2,), (2,)]:
        kb = km.update(kb, world(boards=boards))
        seen.append(kb.values[BOARD])
    assert seen == ["empty", "empty", "empty", "empty", "onion:1", "onion:1", "onion:1", "garnish"]


def test_noticing_that_something_is_gone_takes_the_delay_too() -> None:
    km = model(3)
    ready = world(grills=(10,))
    kb = km.perfect(ready)
    assert kb.values[GRILL] == "ready"
    taken = world(grills=(None,))  # the robot plated the steak
    assert watch(km, kb, taken, 3) == ["ready", "ready", "empty"]


def test_the_humans_own_actions_update_at_once() -> None:
    km = model(3)
    s = world(human=AgentState((3, 1), UP, tiles.MEAT))  # right below the grill, facing it
    kb = km.initial(s)
    s, events = step(ROOM, s, (Action.INTERACT, Action.STAY))
    assert [e.kind for e in events] == ["load"]
    kb = km.update(kb, s, events)
    assert kb.values[GRILL] == "cooking"  # no delay for what the human did itself
    # Chopping is acknowledged at once as well.
    s = world(human=AgentState((4, 1), UP), boards=(0,))
    kb = km.perfect(s)
    s, events = step(ROOM, s, (Action.INTERACT, Action.STAY))
    kb = km.update(kb, s, events)
    assert kb.values[BOARD] == "onion:1"


def test_the_robots_interactions_are_not_the_humans_own() -> None:
    km = model(3)
    s = world(human=AWAY, robot=AgentState((3, 1), UP, tiles.MEAT))
    kb = km.initial(s)
    s, events = step(ROOM, s, (Action.STAY, Action.INTERACT))
    assert [(e.kind, e.agent) for e in events] == [("load", 1)]
    kb = km.update(kb, s, events)
    assert kb.values[GRILL] == "empty"


def test_what_the_robot_holds_is_seen_like_a_station() -> None:
    km = model(3)
    hidden = world(robot=AgentState((9, 5), UP, tiles.ONION))
    kb = km.initial(world())
    kb = km.update(kb, hidden)
    assert kb.values[ROBOT_VAR] == "nothing" and km.gap(kb, hidden) == 1
    in_sight = world(robot=AgentState((3, 1), UP, tiles.ONION))
    values = []
    for _ in range(3):
        kb = km.update(kb, in_sight)
        values.append(kb.values[ROBOT_VAR])
    assert values == ["nothing", "nothing", "onion"]


def test_kb_gap_counts_the_differing_variables() -> None:
    km = model(3)
    kb = km.initial(world())
    busy = world(human=AWAY, robot=AgentState((9, 5), UP, tiles.DIRTY_PLATE), grills=(3,), boards=(1,), sinks=(0,))
    assert km.gap(kb, busy) == 4
    assert kb_gap(kb, km.statuses(busy)) == 4
    assert km.gap(km.perfect(busy), busy) == 0
    # Facing up from (3,3) for 3 ticks shows the grill, the board and the sink: only the robot's
    # load stays unknown.
    looking = replace(busy, agents=(LOOKING, busy.robot))
    gaps = []
    for _ in range(3):
        kb = km.update(kb, looking)
        gaps.append(km.gap(kb, looking))
    assert gaps == [4, 4, 1]
    assert kb.to_dict(km.vars) == {
        "grill@3,0": "cooking",
        "board@4,0": "onion:1",
        "sink@5,0": "dirty:0",
        "robot_holding": "nothing",
    }


@pytest.mark.parametrize("delay", [1, 2, 5])
def test_the_delay_is_a_parameter(delay: int) -> None:
    km = model(delay)
    kb = km.initial(world())
    values = watch(km, kb, world(grills=(1,)), delay + 1)
    assert values == ["empty"] * (delay - 1) + ["cooking", "cooking"]


def test_delay_must_be_positive_and_kb_round_trips() -> None:
    with pytest.raises(ValueError, match="kb_delay must be >= 1"):
        model(0)
    km = model()
    kb = km.update(km.initial(world()), world(grills=(1,)))
    assert KnowledgeBase.from_state_dict(kb.state_dict()) == kb
    assert km.value(kb, "grill") == "empty" and km.value(kb, "robot") == "nothing"


def test_statuses_name_progress_for_boards_and_sinks() -> None:
    km = model()
    cases: list[tuple[dict[str, object], tuple[str, ...]]] = [
        ({"grills": (0,), "boards": (0,), "sinks": (1,)}, ("cooking", "onion:0", "dirty:1", "nothing")),
        ({"grills": (10,), "boards": (2,), "sinks": (2,)}, ("ready", "garnish", "clean", "nothing")),
    ]
    for fields, expected in cases:
        assert km.statuses(world(**fields)) == expected  # type: ignore[arg-type]
    holding = world(robot=AgentState((9, 5), UP, tiles.STEAK_PLATE))
    assert km.statuses(holding)[ROBOT_VAR] == tiles.STEAK_PLATE


def _events_at(pos: Pos) -> tuple[Event, ...]:
    return (Event("chop", 0, None, pos),)


def test_a_touch_elsewhere_does_not_leak_to_other_variables() -> None:
    km = model(3)
    s = world(human=AWAY, grills=(2,), boards=(1,))
    kb = km.update(km.initial(world()), s, _events_at((4, 0)))
    assert kb.values[BOARD] == "onion:1" and kb.values[GRILL] == "empty"


def test_status_value_reads_a_status_back_as_the_station_contents() -> None:
    from steakhouse.perception.knowledge import board_status, grill_status, sink_status, status_value

    for status_of in (board_status, sink_status):
        for value in (None, 0, 1, 2):
            assert status_value(status_of(value, 2), 2) == value
    assert status_value(grill_status(None, 10), 10) is None
    assert status_value(grill_status(10, 10), 10) == 10
    assert status_value(grill_status(4, 10), 10) == 0  # "cooking" does not say how far
