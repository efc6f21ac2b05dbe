"""World rules, one tiny hand-made kitchen, each rule pinned by a step or a few.

x 0123456
0 XXMOXXX      M meat (2,0), O onion (3,0)
1 W1  X2D      W sink (0,1), counter (4,1) reachable from (3,1), (5,1) and (4,2), D plates (6,1)
2 B     S      B board (0,2), S serving (6,2)
3 XXPXXXX      P grill (2,3)
"""

from __future__ import annotations

from dataclasses import FrozenInstanceError, replace

import pytest
from steakhouse.domain import tiles
from steakhouse.domain.layout import Pos, parse_layout
from steakhouse.domain.rules import Event, step
from steakhouse.domain.state import HUMAN, ROBOT, Action, AgentState, WorldState, initial_state

U, D, L, R, S, I = Action.UP, Action.DOWN, Action.LEFT, Action.RIGHT, Action.STAY, Action.INTERACT  # noqa: E741 (I = interact reads best in scripts)
UP, DOWN, LEFT, RIGHT = (0, -1), (0, 1), (-1, 0), (1, 0)
KITCHEN = parse_layout(
    {
        "name": "rules",
        "grid": "\nXXMOXXX\nW1  X2D\nB     S\nXXPXXXX\n",
        "cook_time": 3,
        "chop_time": 2,
        "wash_time": 2,
        "orders": 2,
    },
    "rules.toml",
)
COUNTER: Pos = (4, 1)


def world(
    human: tuple[Pos, Pos, str | None] = ((1, 1), UP, None),
    robot: tuple[Pos, Pos, str | None] = ((5, 1), UP, None),
    **fields: object,
) -> WorldState:
    return replace(initial_state(KITCHEN), agents=(AgentState(*human), AgentState(*robot)), **fields)


def go(state: WorldState, human: Action = S, robot: Action = S) -> tuple[WorldState, tuple[Event, ...]]:
    after, events = step(KITCHEN, state, (human, robot))
    assert after.tick == state.tick + 1
    return after, events


def kinds(events: tuple[Event, ...]) -> list[tuple[str, int | None, str | None]]:
    return [(e.kind, e.agent, e.obj) for e in events]


# --- movement and facing --------------------------------------------------------------------------


def test_move_onto_floor_moves_and_faces() -> None:
    after, events = go(world(), R, D)
    assert after.human == AgentState((2, 1), RIGHT) and after.robot == AgentState((5, 2), DOWN)
    assert events == ()


@pytest.mark.parametrize(("action", "facing"), [(U, UP), (L, LEFT)])
def test_move_into_counter_or_station_only_turns(action: Action, facing: Pos) -> None:
    after, _ = go(world(), action)  # up: counter (1,0); left: sink (0,1)
    assert after.human == AgentState((1, 1), facing)


def test_stay_and_interact_do_not_move_or_turn() -> None:
    start = world(human=((2, 2), RIGHT, None))
    for action in (S, I):
        after, _ = go(start, action)
        assert after.human == start.human


# --- collisions (documented in rules.py) ---------------------------------------------------------


def test_same_destination_neither_moves_both_turn() -> None:
    after, _ = go(world(human=((2, 2), UP, None), robot=((4, 2), UP, None)), R, L)
    assert after.human == AgentState((2, 2), RIGHT) and after.robot == AgentState((4, 2), LEFT)


def test_swap_is_refused() -> None:
    after, _ = go(world(human=((2, 2), UP, None), robot=((3, 2), UP, None)), R, L)
    assert after.human.pos == (2, 2) and after.robot.pos == (3, 2)
    assert after.human.facing == RIGHT and after.robot.facing == LEFT


def test_cannot_walk_into_a_standing_agent() -> None:
    after, _ = go(world(human=((2, 2), UP, None), robot=((3, 2), UP, None)), R, S)
    assert after.human == AgentState((2, 2), RIGHT) and after.robot.pos == (3, 2)


def test_may_follow_into_the_tile_being_left() -> None:
    after, _ = go(world(human=((2, 2), UP, None), robot=((3, 2), UP, None)), R, R)
    assert after.human.pos == (3, 2) and after.robot.pos == (4, 2)


def test_following_an_agent_that_is_blocked_is_refused() -> None:
    # The robot's move up hits the counter (4,1): it stays, so the human cannot enter its tile.
    after, _ = go(world(human=((3, 2), UP, None), robot=((4, 2), UP, None)), R, U)
    assert after.human == AgentState((3, 2), RIGHT) and after.robot == AgentState((4, 2), UP)


# --- counters ------------------------------------------------------------------------------------


def test_counter_drop_pickup_swap_and_empty_bump() -> None:
    at_counter = ((3, 1), RIGHT)
    s, ev = go(world(human=(*at_counter, tiles.ONION)), I)
    assert s.human.holding is None and s.counter_at(COUNTER) == tiles.ONION
    assert kinds(ev) == [("drop", HUMAN, tiles.ONION)] and ev[0].pos == COUNTER
    s, ev = go(replace(s, agents=(AgentState(*at_counter, tiles.MEAT), s.robot)), I)
    assert s.human.holding == tiles.ONION and s.counter_at(COUNTER) == tiles.MEAT
    assert kinds(ev) == [("swap", HUMAN, tiles.MEAT)]
    s, ev = go(replace(s, agents=(AgentState(*at_counter), s.robot)), I)
    assert s.human.holding == tiles.MEAT and s.counters == ()
    assert kinds(ev) == [("pickup", HUMAN, tiles.MEAT)]
    s2, ev = go(replace(s, agents=(AgentState(*at_counter), s.robot)), I)
    assert kinds(ev) == [("bump", HUMAN, None)] and s2.counters == () and s2.human.holding is None


def test_counters_stay_sorted_so_equal_worlds_are_equal() -> None:
    a = world(human=((1, 1), UP, tiles.ONION), robot=((3, 1), RIGHT, tiles.MEAT))
    s, _ = go(a, I, I)
    assert s.counters == (((1, 0), tiles.ONION), (COUNTER, tiles.MEAT))


def test_interactions_apply_human_first_on_a_shared_counter() -> None:
    # Both face the counter (4,1): the human drops, then the robot picks up what was dropped.
    s, ev = go(world(human=((3, 1), RIGHT, tiles.ONION), robot=((5, 1), LEFT, None)), I, I)
    assert kinds(ev) == [("drop", HUMAN, tiles.ONION), ("pickup", ROBOT, tiles.ONION)]
    assert s.human.holding is None and s.robot.holding == tiles.ONION and s.counters == ()


def test_interact_facing_floor_or_the_other_agent_bumps() -> None:
    s, ev = go(world(human=((2, 2), RIGHT, tiles.MEAT), robot=((3, 2), UP, None)), I)
    assert kinds(ev) == [("bump", HUMAN, tiles.MEAT)] and s.human.holding == tiles.MEAT


# --- dispensers ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("pos", "facing", "obj"),
    [((2, 1), UP, tiles.MEAT), ((3, 1), UP, tiles.ONION), ((5, 1), RIGHT, tiles.DIRTY_PLATE)],
)
def test_dispensers_hand_out_to_empty_hands_only(pos: Pos, facing: Pos, obj: str) -> None:
    s, ev = go(world(human=(pos, facing, None), robot=((4, 2), UP, None)), I)
    assert s.human.holding == obj and kinds(ev) == [("dispense", HUMAN, obj)]
    s2, ev = go(s, I)
    assert s2.human.holding == obj and kinds(ev) == [("bump", HUMAN, obj)]


# --- sink ----------------------------------------------------------------------------------------


def test_sink_load_rinse_and_take_clean_plate() -> None:
    at_sink = ((1, 1), LEFT)
    s, ev = go(world(human=(*at_sink, tiles.DIRTY_PLATE)), I)
    assert s.sinks == (0,) and s.human.holding is None and kinds(ev) == [("load", HUMAN, tiles.DIRTY_PLATE)]
    s, ev = go(s, I)
    assert s.sinks == (1,) and kinds(ev) == [("rinse", HUMAN, None)]
    s, ev = go(s)  # a sink does not wash by itself
    assert s.sinks == (1,)
    s, ev = go(s, I)
    assert s.sinks == (2,) and kinds(ev) == [("wash_done", HUMAN, None)]
    s, ev = go(s, I)
    assert s.sinks == (None,) and s.human.holding == tiles.CLEAN_PLATE
    assert kinds(ev) == [("pickup", HUMAN, tiles.CLEAN_PLATE)]


@pytest.mark.parametrize(
    ("sink", "held"),
    [(None, tiles.MEAT), (None, tiles.CLEAN_PLATE), (0, tiles.DIRTY_PLATE), (2, tiles.DIRTY_PLATE), (1, tiles.ONION)],
)
def test_sink_refuses(sink: int | None, held: str) -> None:
    s, ev = go(world(human=((1, 1), LEFT, held), sinks=(sink,)), I)
    assert kinds(ev) == [("bump", HUMAN, held)] and s.sinks == (sink,) and s.human.holding == held


# --- grill ---------------------------------------------------------------------------------------


def test_grill_cooks_by_itself_and_is_ready_at_cook_time() -> None:
    at_grill = ((2, 2), DOWN)
    s, ev = go(world(human=(*at_grill, tiles.MEAT)), I)
    # The step that puts the meat on counts as its first tick of cooking.
    assert kinds(ev) == [("load", HUMAN, tiles.MEAT)] and s.grills == (1,) and s.human.holding is None
    s, ev = go(s)
    assert s.grills == (2,) and ev == ()
    s, ev = go(s)
    assert s.grills == (3,) and [e.kind for e in ev] == ["steak_ready"]
    assert ev[0].agent is None and ev[0].pos == (2, 3)
    for _ in range(3):  # ready stays ready, no second event
        s, ev = go(s)
        assert s.grills == (3,) and ev == ()


def test_plating_a_ready_steak_needs_a_clean_plate() -> None:
    at_grill = ((2, 2), DOWN)
    for held in (None, tiles.DIRTY_PLATE, tiles.MEAT, tiles.ONION):
        s, ev = go(world(human=(*at_grill, held), grills=(3,)), I)
        assert kinds(ev) == [("bump", HUMAN, held)] and s.grills == (3,)
    s, ev = go(world(human=(*at_grill, tiles.CLEAN_PLATE), grills=(3,)), I)
    assert kinds(ev) == [("plate_steak", HUMAN, tiles.STEAK_PLATE)]
    assert s.human.holding == tiles.STEAK_PLATE and s.grills == (None,)


def test_grill_refuses_unready_and_occupied() -> None:
    at_grill = ((2, 2), DOWN)
    s, ev = go(world(human=(*at_grill, tiles.CLEAN_PLATE), grills=(1,)), I)
    assert kinds(ev) == [("bump", HUMAN, tiles.CLEAN_PLATE)] and s.grills == (2,)
    s, ev = go(world(human=(*at_grill, tiles.MEAT), grills=(1,)), I)
    assert kinds(ev) == [("bump", HUMAN, tiles.MEAT)] and s.human.holding == tiles.MEAT


# --- chopping board ------------------------------------------------------------------------------


def test_board_chops_to_garnish_and_garnishes_a_plated_steak() -> None:
    at_board = ((1, 2), LEFT)
    s, ev = go(world(human=(*at_board, tiles.ONION)), I)
    assert s.boards == (0,) and kinds(ev) == [("load", HUMAN, tiles.ONION)]
    s, _ = go(s)
    assert s.boards == (0,)  # chopping needs hands, not time
    s, ev = go(s, I)
    assert s.boards == (1,) and kinds(ev) == [("chop", HUMAN, None)]
    s, ev = go(s, I)
    assert s.boards == (2,) and kinds(ev) == [("chop_done", HUMAN, None)]
    s, ev = go(s, I)
    assert s.boards == (2,) and kinds(ev) == [("bump", HUMAN, None)]  # garnish cannot be chopped more
    s, ev = go(replace(s, agents=(AgentState(*at_board, tiles.STEAK_PLATE), s.robot)), I)
    assert kinds(ev) == [("garnish", HUMAN, tiles.DISH)] and s.human.holding == tiles.DISH and s.boards == (None,)


@pytest.mark.parametrize(
    ("board", "held"),
    [(1, tiles.STEAK_PLATE), (None, tiles.STEAK_PLATE), (0, tiles.ONION), (2, tiles.CLEAN_PLATE), (2, tiles.ONION)],
)
def test_board_refuses(board: int | None, held: str) -> None:
    s, ev = go(world(human=((1, 2), LEFT, held), boards=(board,)), I)
    assert kinds(ev) == [("bump", HUMAN, held)] and s.boards == (board,) and s.human.holding == held


# --- serving and orders --------------------------------------------------------------------------


def test_serving_completes_orders_and_n_orders_need_n_deliveries() -> None:
    at_pass = ((5, 2), RIGHT)
    s = world(human=(*at_pass, tiles.DISH), robot=((1, 1), UP, None))
    assert s.orders == 2 and s.orders_left == 2 and not s.done
    s, ev = go(s, I)
    assert kinds(ev) == [("deliver", HUMAN, tiles.DISH)] and s.delivered == 1 and s.human.holding is None
    assert not s.done and s.orders_left == 1  # the original ended here, one order early
    s, ev = go(replace(s, agents=(AgentState(*at_pass, tiles.DISH), s.robot)), I)
    assert s.delivered == 2 and s.done and s.orders_left == 0
    s, ev = go(replace(s, agents=(AgentState(*at_pass, tiles.DISH), s.robot)), I)
    assert kinds(ev) == [("bump", HUMAN, tiles.DISH)] and s.delivered == 2  # nothing left to order


@pytest.mark.parametrize("held", [None, tiles.STEAK_PLATE, tiles.CLEAN_PLATE, tiles.MEAT])
def test_serving_takes_only_finished_dishes(held: str | None) -> None:
    s, ev = go(world(human=((5, 2), RIGHT, held)), I)
    assert kinds(ev) == [("bump", HUMAN, held)] and s.delivered == 0


def test_a_whole_order_by_hand() -> None:
    """Human and robot make one dish together; every rule in sequence, incl. a counter handover."""
    letters = {"U": U, "D": D, "L": L, "R": R, "S": S, "I": I}
    s = world(human=((2, 1), UP, None), robot=((5, 1), RIGHT, None))

    def play(script: str) -> tuple[Event, ...]:
        nonlocal s
        events: tuple[Event, ...] = ()
        for pair in script.split():
            s, events = go(s, letters[pair[0]], letters[pair[1]])
        return events

    play("II DD IL UU RI IS")  # meat on the grill; the robot hands a dirty plate over the counter
    assert s.human.holding == tiles.DIRTY_PLATE and s.counters == () and s.grills == (3,)
    play("LL LU II ID IL IL")  # the human washes it; the robot fetches an onion to the board
    assert s.human.holding == tiles.CLEAN_PLATE and s.sinks == (None,) and s.robot.holding == tiles.ONION
    play("RI DI II")  # the human plates the steak while the robot chops
    assert s.human.holding == tiles.STEAK_PLATE and s.grills == (None,) and s.boards == (2,)
    play("SU LS IS")  # the robot steps aside, the human garnishes
    assert s.human.holding == tiles.DISH and s.boards == (None,)
    events = play("RS RS RS RS IS")
    assert s.delivered == 1 and s.human.holding is None and kinds(events) == [("deliver", HUMAN, tiles.DISH)]
    assert s.tick == 23


# --- the step itself -----------------------------------------------------------------------------


def test_step_is_pure_and_states_are_frozen() -> None:
    s = world(human=((2, 2), DOWN, tiles.MEAT))
    before = s.to_dict()
    a1 = step(KITCHEN, s, (I, R))
    a2 = step(KITCHEN, s, (I, R))
    assert a1 == a2 and s.to_dict() == before
    with pytest.raises(FrozenInstanceError):
        s.tick = 5  # type: ignore[misc]
