"""The simulated human: the greedy rules on hand-made KB values, and perfect perception."""

from __future__ import annotations

from dataclasses import replace

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.human_model import GreedyHuman, choose_subtask, subtask_options
from steakhouse.agents.registry import make_policy
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import HUMAN, AgentState, WorldState, initial_state
from steakhouse.sim.episode import run_episode

PRACTICE = resolve_layout("practice")  # one grill, one board, one sink
K = kitchen(PRACTICE)


def kb(grill: str, board: str, sink: str, robot: str = "nothing") -> tuple[str, ...]:
    assert [v.kind for v in K.knowledge.vars] == ["grill", "board", "sink", "robot"]
    return (grill, board, sink, robot)


@pytest.mark.parametrize(
    ("values", "partner", "current", "expected"),
    [
        (kb("empty", "empty", "empty"), "nothing", None, "pickup_meat"),
        (kb("empty", "empty", "empty"), tiles.MEAT, None, "pickup_onion"),  # the robot brings the meat
        (kb("cooking", "empty", "empty"), "nothing", None, "pickup_onion"),
        (kb("cooking", "empty", "empty"), tiles.ONION, None, "pickup_plate"),
        (kb("cooking", "onion:0", "empty"), "nothing", None, "pickup_plate"),
        (kb("cooking", "onion:0", "empty"), tiles.DIRTY_PLATE, None, "chop_onion"),
        (kb("cooking", "onion:1", "dirty:0"), "nothing", None, "chop_onion"),
        (kb("ready", "garnish", "dirty:1"), "nothing", None, "wash_plate"),
        (kb("cooking", "garnish", "clean"), "nothing", None, "pickup_clean_plate"),
        (kb("ready", "garnish", "clean"), "nothing", None, "pickup_clean_plate"),
        (kb("cooking", "garnish", "empty"), tiles.DIRTY_PLATE, None, "pickup_plate"),  # nothing else to do
        (kb("empty", "garnish", "clean"), tiles.MEAT, None, "pickup_plate"),  # no steak yet: leave the clean plate
        # Keep chopping / washing once started, even when an earlier rule would fire.
        (kb("empty", "onion:1", "empty"), "nothing", "chop_onion", "chop_onion"),
        (kb("empty", "empty", "dirty:1"), "nothing", "wash_plate", "wash_plate"),
        # ... but not once that station is done.
        (kb("empty", "garnish", "empty"), "nothing", "chop_onion", "pickup_meat"),
        (kb("empty", "empty", "clean"), "nothing", "wash_plate", "pickup_meat"),
    ],
)
def test_empty_handed_rules(values: tuple[str, ...], partner: str, current: str | None, expected: str) -> None:
    assert choose_subtask(K, values, None, partner, current) == expected


@pytest.mark.parametrize(
    ("holding", "values", "expected"),
    [
        (tiles.MEAT, kb("empty", "garnish", "clean"), "place_meat"),
        (tiles.MEAT, kb("cooking", "empty", "empty"), "place_on_counter"),  # the grill is known taken
        (tiles.ONION, kb("ready", "empty", "empty"), "place_onion"),
        (tiles.ONION, kb("empty", "onion:0", "empty"), "place_on_counter"),
        (tiles.DIRTY_PLATE, kb("empty", "empty", "empty"), "place_plate"),
        (tiles.DIRTY_PLATE, kb("empty", "empty", "dirty:0"), "place_on_counter"),
        (tiles.CLEAN_PLATE, kb("cooking", "empty", "empty"), "pickup_steak"),
        (tiles.CLEAN_PLATE, kb("ready", "empty", "empty"), "pickup_steak"),
        (tiles.CLEAN_PLATE, kb("empty", "empty", "empty"), "place_on_counter"),  # no steak coming
        (tiles.STEAK_PLATE, kb("empty", "empty", "empty"), "pickup_garnish"),
        (tiles.DISH, kb("cooking", "onion:0", "dirty:0"), "deliver_dish"),
    ],
)
def test_holding_rules(holding: str, values: tuple[str, ...], expected: str) -> None:
    chosen = choose_subtask(K, values, holding, "nothing", None)
    assert chosen == expected and subtasks.can_start(chosen, holding)


def hidden_robot_world(robot_holding: str | None) -> WorldState:
    """The human at (2,3) faces the pass (left); the robot at (6,1) is behind its back."""
    s = initial_state(PRACTICE)
    return replace(s, agents=(AgentState((2, 3), (-1, 0)), AgentState((6, 1), (0, -1), robot_holding)))


def test_the_human_acts_on_its_kb_not_on_the_world() -> None:
    human = GreedyHuman(K, tie_break="fixed")
    s = hidden_robot_world(tiles.MEAT)
    mind = human.observe(human.initial(initial_state(PRACTICE)), s, ())
    assert not K.knowledge.in_view(s, K.knowledge.vars[-1])
    assert mind.kb.values[-1] == "nothing"
    action, mind = human.act(mind, s, make_rng(0, "human", 0))
    assert mind.subtask == "pickup_meat"  # it does not know the robot already has meat
    assert action == subtasks.next_action(PRACTICE, K.paths, s, HUMAN, "pickup_meat", make_rng(0, "human", 0))


def test_perfect_perception_sees_everything_at_once() -> None:
    human = GreedyHuman(K, perfect_perception=True, tie_break="fixed")
    s = hidden_robot_world(tiles.MEAT)
    mind = human.observe(human.initial(initial_state(PRACTICE)), s, ())
    assert mind.kb.values == K.knowledge.statuses(s)
    _, mind = human.act(mind, s, make_rng(0, "human", 0))
    assert mind.subtask == "pickup_onion"
    busy = replace(s, grills=(4,), boards=(1,), sinks=(0,))
    assert K.knowledge.gap(human.observe(mind, busy, ()).kb, busy) == 0


def test_acting_is_deterministic_per_seed_and_tick() -> None:
    human = GreedyHuman(K)
    s = initial_state(PRACTICE)
    mind = human.initial(s)
    runs = {human.act(mind, s, make_rng(3, "human", t))[0] for t in [5, 5, 5]}
    assert len(runs) == 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_perfectly_perceiving_human_has_no_kb_gap(seed: int) -> None:
    robot = make_policy("greedy", K, {})
    perfect = run_episode(K, robot, seed, perfect_human=True)
    limited = run_episode(K, robot, seed)
    assert perfect.completed and perfect.kb_gap_mean == 0 and perfect.kb_gap_max == 0
    assert limited.completed and limited.kb_gap_max >= 1


# --- ties among equally valuable subtasks (paper Sec. II) ----------------------------------------


def test_equally_valuable_subtasks_are_one_tier() -> None:
    everything_missing = kb("empty", "empty", "empty")
    gather = ("pickup_meat", "pickup_onion", "pickup_plate")
    assert subtask_options(K, everything_missing, None, "nothing", None) == gather
    assert subtask_options(K, everything_missing, None, tiles.MEAT, None) == ("pickup_onion", "pickup_plate")
    prepare = ("chop_onion", "wash_plate")
    assert subtask_options(K, kb("cooking", "onion:0", "dirty:0"), None, "nothing", None) == prepare
    # Carrying something leaves one option; so does continuing a chop.
    assert subtask_options(K, everything_missing, tiles.ONION, "nothing", None) == ("place_onion",)
    assert subtask_options(K, kb("empty", "onion:1", "empty"), None, "nothing", "chop_onion") == ("chop_onion",)


def test_random_tie_break_is_seeded_and_covers_the_tier() -> None:
    values = kb("empty", "empty", "empty")
    picks = {choose_subtask(K, values, None, "nothing", None, make_rng(s, "human", 0)) for s in range(40)}
    assert picks == {"pickup_meat", "pickup_onion", "pickup_plate"}
    again = [choose_subtask(K, values, None, "nothing", None, make_rng(7, "human", t)) for t in (3, 3)]
    assert again[0] == again[1]
    # The fixed order (rng None) is the rules' first option.
    assert choose_subtask(K, values, None, "nothing", None) == "pickup_meat"


def test_a_choice_among_equals_is_kept_while_it_stays_among_them() -> None:
    values = kb("empty", "empty", "empty")
    for seed in range(10):
        assert choose_subtask(K, values, None, "nothing", "pickup_plate", make_rng(seed, "human", 0)) == "pickup_plate"


def test_unknown_tie_break_is_refused() -> None:
    with pytest.raises(ValueError, match="tie_break"):
        GreedyHuman(K, tie_break="alphabetical")


# --- interruptions (paper Sec. VII-A) ------------------------------------------------------------


def test_changing_an_unfinished_subtask_is_an_interruption() -> None:
    """The human walks for meat; it then sees the robot holding meat (its KB changes) and turns to
    an onion: an interruption. Finishing a subtask and starting the next is not one."""
    human = GreedyHuman(K, tie_break="fixed")
    s = initial_state(PRACTICE)
    mind = human.initial(s)
    _, mind = human.act(mind, s, make_rng(0, "human", 0))
    assert mind.subtask == "pickup_meat" and not mind.interrupted
    _, mind = human.act(mind, s, make_rng(0, "human", 1))
    assert not mind.interrupted  # same subtask, still going
    robot_var = len(K.knowledge.vars) - 1
    told = replace(mind, kb=replace(mind.kb, values=(*mind.kb.values[:robot_var], tiles.MEAT)))
    _, after = human.act(told, s, make_rng(0, "human", 2))
    assert after.subtask == "pickup_onion" and after.interrupted
    # Its hands changed (it got the meat): the pickup is finished, the next subtask no interruption.
    with_meat = replace(s, agents=(replace(s.human, holding=tiles.MEAT), s.robot))
    assert human.finished(told, with_meat)
    _, after = human.act(told, with_meat, make_rng(0, "human", 2))
    assert after.subtask == "place_meat" and not after.interrupted


def test_chopping_is_finished_by_the_last_chop_not_by_someone_else() -> None:
    human = GreedyHuman(K, tie_break="fixed")
    s = initial_state(PRACTICE)
    base = human.initial(s)
    garnish = replace(base.kb, values=("empty", "garnish", "empty", "nothing"))
    onion = replace(base.kb, values=("empty", "onion:1", "empty", "nothing"))
    chopping = replace(base, subtask="chop_onion", interacted=True)
    assert human.finished(replace(chopping, kb=garnish), s)  # its own last chop
    assert not human.finished(replace(chopping, kb=onion), s)  # one chop of several
    walking = replace(base, subtask="chop_onion", interacted=False)
    assert not human.finished(replace(walking, kb=garnish), s)  # someone else chopped it
    _, after = human.act(replace(walking, kb=garnish), s, make_rng(0, "human", 0))
    assert after.interrupted and after.subtask == "pickup_meat"
