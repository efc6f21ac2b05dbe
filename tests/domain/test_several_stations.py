"""Kitchens with several grills, boards or sinks: an agent heads for the station its subtask
suits (a free board for an onion, the board holding the onion to chop), so it cannot fail at a
taken one over and over while another is free. The original maps have one of each kind, where
the nearest station is the target as before."""

from __future__ import annotations

from dataclasses import replace

from steakhouse.agents.context import kitchen
from steakhouse.agents.human_model import GreedyHuman
from steakhouse.agents.registry import make_policy
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import available_layouts, parse_layout
from steakhouse.domain.paths import build_path_tables
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import HUMAN, Action, AgentState, initial_state
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.episode import run_episode

# Two boards: (1, 1) next to the human's start, (7, 1) across the room; two sinks, two grills.
TWO_OF_EACH = parse_layout(
    {
        "name": "two_of_each",
        "grid": """
XBXXXXXBX
X1     2X
X       X
W       W
X       X
XPXOMDSPX
""",
    }
)
PATHS = build_path_tables(TWO_OF_EACH)


def holding(state, obj):  # type: ignore[no-untyped-def]
    return replace(state, agents=(AgentState(state.human.pos, state.human.facing, obj), state.robot))


def test_an_onion_goes_to_the_free_board_when_the_near_one_is_taken() -> None:
    s = holding(initial_state(TWO_OF_EACH), tiles.ONION)
    assert subtasks.target(TWO_OF_EACH, PATHS, s, s.human, "place_onion") == (1, 0)
    taken = replace(s, boards=(0, None))
    assert subtasks.target(TWO_OF_EACH, PATHS, taken, taken.human, "place_onion") == (7, 0)


def test_chopping_and_garnishing_go_where_the_onion_is() -> None:
    s = initial_state(TWO_OF_EACH)
    far_onion = replace(s, boards=(None, 1))
    assert subtasks.target(TWO_OF_EACH, PATHS, far_onion, s.human, "chop_onion") == (7, 0)
    steak = holding(replace(s, boards=(1, TWO_OF_EACH.chop_time)), tiles.STEAK_PLATE)
    assert subtasks.target(TWO_OF_EACH, PATHS, steak, steak.human, "pickup_garnish") == (7, 0)
    # Nothing chopped yet anywhere: the onion being chopped is the one to wait for.
    waiting = holding(replace(s, boards=(None, 1)), tiles.STEAK_PLATE)
    assert subtasks.target(TWO_OF_EACH, PATHS, waiting, waiting.human, "pickup_garnish") == (7, 0)


def test_grills_and_sinks_are_chosen_by_what_they_hold() -> None:
    s = initial_state(TWO_OF_EACH)
    near_grill, far_grill = TWO_OF_EACH.positions(tiles.GRILL)
    cooking_far = holding(replace(s, grills=(None, 3)), tiles.CLEAN_PLATE)
    assert subtasks.target(TWO_OF_EACH, PATHS, cooking_far, cooking_far.human, "pickup_steak") == far_grill
    meat = holding(replace(s, grills=(3, None)), tiles.MEAT)
    assert subtasks.target(TWO_OF_EACH, PATHS, meat, meat.human, "place_meat") == far_grill
    near_sink, far_sink = TWO_OF_EACH.positions(tiles.SINK)
    dirty_far = replace(s, sinks=(None, 0))
    assert subtasks.target(TWO_OF_EACH, PATHS, dirty_far, s.human, "wash_plate") == far_sink
    clean_far = replace(s, sinks=(0, TWO_OF_EACH.wash_time))
    assert subtasks.target(TWO_OF_EACH, PATHS, clean_far, s.human, "pickup_clean_plate") == far_sink
    assert near_grill != far_grill and near_sink != far_sink


def test_one_station_of_a_kind_is_the_target_whatever_it_holds() -> None:
    layout = available_layouts()["island_1"]
    paths = build_path_tables(layout)
    s = holding(initial_state(layout), tiles.ONION)
    board = layout.positions(tiles.BOARD)[0]
    assert subtasks.target(layout, paths, replace(s, boards=(0,)), s.agents[HUMAN], "place_onion") == board


def test_a_kitchen_with_two_boards_is_finished_not_deadlocked() -> None:
    """generated_3 has two boards: before, the human failed at the taken one for ever and the
    robot chopped at the empty one for ever (0 of 4 orders in 400 ticks)."""
    k = kitchen(TWO_OF_EACH, FovConfig(), 3)
    result = run_episode(k, make_policy("greedy", k), seed=0, horizon=400)
    assert result.completed, result.to_dict()


def test_the_simulated_human_heads_for_the_board_its_kb_names() -> None:
    """Its KB says the far board holds an onion and the near one a garnish (stale: both are
    empty): it chooses to chop and walks to the far board, the redundant trip a stale KB costs,
    instead of failing at the near board for ever."""
    k = kitchen(TWO_OF_EACH, FovConfig(), 3)
    human = GreedyHuman(k)
    state = initial_state(TWO_OF_EACH)
    mind = human.initial(state)
    keys = [v.key for v in k.knowledge.vars]
    stale = list(mind.kb.values)
    stale[keys.index("board@7,0")] = "onion:0"
    stale[keys.index("board@1,0")] = "garnish"
    for kind in ("grill", "sink"):  # nothing to gather: the prepare tier (chop) is what is left
        for i, key in enumerate(keys):
            if key.startswith(kind):
                stale[i] = "cooking" if kind == "grill" else "clean"
    mind = replace(mind, kb=replace(mind.kb, values=tuple(stale)))
    assert human._believed(mind.kb.values)[1] == (TWO_OF_EACH.chop_time, 0)
    action, after = human.act(mind, state, make_rng(0, "human", 0))
    assert after.subtask == "chop_onion"
    assert action == Action.RIGHT  # towards (7, 0), not up into the near board at (1, 0)
