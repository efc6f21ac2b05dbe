"""Subtasks: what may be picked when, and walking one through to its end."""

from __future__ import annotations

from dataclasses import replace

import pytest
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import available_layouts, parse_layout
from steakhouse.domain.paths import build_path_tables
from steakhouse.domain.rules import step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import HUMAN, ROBOT, Action, AgentState, WorldState, initial_state
from steakhouse.domain.subtasks import Progress

LAYOUT = available_layouts()["practice"]
PATHS = build_path_tables(LAYOUT)
CONTRACT = {
    "pickup_meat",
    "pickup_onion",
    "pickup_plate",
    "chop_onion",
    "wash_plate",
    "pickup_clean_plate",
    "pickup_steak",
    "pickup_garnish",
    "deliver_dish",
    "place_on_counter",
}


def test_contract_names_exist() -> None:
    assert set(subtasks.SUBTASK_NAMES) >= CONTRACT


@pytest.mark.parametrize(
    ("holding", "offered"),
    [
        (None, {"pickup_meat", "pickup_onion", "pickup_plate", "chop_onion", "wash_plate", "pickup_clean_plate"}),
        (tiles.MEAT, {"place_meat", "place_on_counter"}),
        (tiles.CLEAN_PLATE, {"pickup_steak", "place_on_counter"}),
        (tiles.STEAK_PLATE, {"pickup_garnish", "place_on_counter"}),
        (tiles.DISH, {"deliver_dish", "place_on_counter"}),
    ],
)
def test_available_matches_can_start(holding: str | None, offered: set[str]) -> None:
    assert set(subtasks.available(holding)) == offered
    assert all(subtasks.can_start(n, holding) for n in offered)
    assert not subtasks.can_start("place_on_counter", None)


def run_subtask(name: str, state: WorldState, who: int = HUMAN, limit: int = 40) -> tuple[Progress, WorldState, int]:
    """Drive one agent through a subtask (the other stays) until it is done or fails."""
    for tick in range(limit):
        action = subtasks.next_action(LAYOUT, PATHS, state, who, name, make_rng(0, "human", tick))
        actions = (action, Action.STAY) if who == HUMAN else (Action.STAY, action)
        after, events = step(LAYOUT, state, actions)
        result = subtasks.progress(LAYOUT, state, after, who, name, action, events)
        state = after
        if result is not Progress.ACTIVE:
            return result, state, tick + 1
    return Progress.ACTIVE, state, limit


def test_pickup_meat_walks_the_shortest_path_then_interacts() -> None:
    start = initial_state(LAYOUT)
    meat = LAYOUT.positions(tiles.MEAT_DISPENSER)[0]
    expected = PATHS.distance(start.human, meat) + 1
    result, state, ticks = run_subtask("pickup_meat", start)
    assert result is Progress.DONE and state.human.holding == tiles.MEAT and ticks == expected


def test_chop_onion_repeats_until_garnish() -> None:
    start = replace(initial_state(LAYOUT), boards=(0,))
    result, state, _ = run_subtask("chop_onion", start)
    assert result is Progress.DONE and state.boards == (LAYOUT.chop_time,)


def test_place_meat_on_a_busy_grill_fails() -> None:
    s = initial_state(LAYOUT)
    s = replace(s, grills=(2,), agents=(AgentState(s.human.pos, s.human.facing, tiles.MEAT), s.robot))
    result, state, _ = run_subtask("place_meat", s)
    assert result is Progress.FAILED and state.human.holding == tiles.MEAT


def test_place_on_counter_uses_an_empty_counter() -> None:
    s = initial_state(LAYOUT)
    s = replace(s, agents=(s.human, AgentState(s.robot.pos, s.robot.facing, tiles.ONION)))
    result, state, _ = run_subtask("place_on_counter", s, who=ROBOT)
    assert result is Progress.DONE and state.robot.holding is None
    assert [obj for _, obj in state.counters] == [tiles.ONION]


def test_agents_meeting_head_on_get_past_each_other() -> None:
    """Each stands on the other's only shortest way on (the detour costs 2 more): neither may wait
    for the other forever."""
    hall = parse_layout({"name": "hall", "grid": "\nXXXXXXXXX\nW1     2B\nX       X\nXXMOPDSXX\n"})
    paths = build_path_tables(hall)
    start = replace(
        initial_state(hall),
        agents=(AgentState((3, 1), (1, 0), tiles.ONION), AgentState((4, 1), (-1, 0), tiles.DIRTY_PLATE)),
    )
    for seed in range(20):
        state, loaded = start, set()
        for tick in range(60):
            h = subtasks.next_action(hall, paths, state, HUMAN, "place_onion", make_rng(seed, "human", tick))
            r = subtasks.next_action(hall, paths, state, ROBOT, "place_plate", make_rng(seed, "robot", tick))
            state, events = step(hall, state, (h, r))
            loaded |= {(e.agent, e.obj) for e in events if e.kind == "load"}
            if len(loaded) == 2:
                break
        assert loaded == {(HUMAN, tiles.ONION), (ROBOT, tiles.DIRTY_PLATE)}, f"seed {seed}: stuck at {state.agents}"
