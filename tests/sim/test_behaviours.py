"""sim/behaviours.py and sim/situation.py: the detectors on hand-made runs, the rates and their
test, the CLI's JSON contract and refusals. The rates themselves: tests/agents/test_scenarios.py."""

from __future__ import annotations

import json

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.cli.main import main
from steakhouse.domain import tiles
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.rules import Event
from steakhouse.domain.state import ROBOT, Action, AgentState
from steakhouse.sim import behaviours
from steakhouse.sim.behaviours import SCENARIO_NAMES, axis_changes, behaviour_rates, scenario, stay_in_view
from steakhouse.sim.situation import NOTHING, Run, Setup, Tick, informed, robot_event, seen_streak, with_stale


def test_axis_changes_counts_turns_not_stays() -> None:
    assert axis_changes([(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]) == 1  # an L
    assert axis_changes([(0, 0), (1, 0), (1, 1), (2, 1), (2, 2)]) == 3  # a staircase
    assert axis_changes([(0, 0), (0, 0), (1, 0), (1, 0), (1, 1)]) == 1  # stays are skipped
    assert axis_changes([(0, 0)]) == 0


def _run(seen: list[bool], holding: str | None, load_at: int | None, human_knows_from: int | None) -> Run:
    """A hand-made run on u_shaped_3: the robot holds `holding` throughout, is in the human's FOV
    on the `seen` ticks, loads it at `load_at`, and the human's KB has it from `human_knows_from`."""
    layout = resolve_layout("u_shaped_3")
    k = kitchen(layout)
    setup = Setup("u_shaped_3", AgentState((5, 5), (0, -1)), AgentState((5, 3), (0, -1), holding))
    state = setup.state(layout)
    stale = with_stale(k.knowledge.initial(state), k.knowledge, NOTHING)
    knows = k.knowledge.perfect(state)
    r = Run("test", k)
    for i, s in enumerate(seen):
        kb = knows if human_knows_from is not None and i >= human_knows_from else stale
        events = (Event("load", ROBOT, holding, (2, 3)),) if i == load_at else ()
        r.ticks.append(Tick(state, Action.STAY, Action.STAY, None, kb, {}, s, events))
    return r


def test_stay_in_view_needs_kb_delay_ticks_in_view_before_the_load() -> None:
    plate = tiles.DIRTY_PLATE
    assert stay_in_view(_run([False, True, True, True, False], plate, 4, None))
    assert not stay_in_view(_run([True, True, False, True, True], plate, 4, None))  # broken streak
    assert not stay_in_view(_run([False, True, True, True, False], plate, None, None))  # never loaded
    r = _run([True, True, True], plate, 2, 1)
    assert seen_streak(r, plate) == 3 and seen_streak(r, plate, until=2) == 2
    assert informed(r, plate) == 1 and informed(r, plate, until=1) is None
    assert robot_event(r, "load", plate) == 2 and robot_event(r, "load", tiles.ONION) is None


def test_reveal_needs_the_human_informed_before_the_load() -> None:
    onion = tiles.ONION
    assert behaviours.reveal_onion(_run([True] * 6, onion, 5, 3))
    assert behaviours.reveal_onion(_run([True] * 6, onion, 3, 3))  # informed on the tick it loads
    assert not behaviours.reveal_onion(_run([True] * 6, onion, 2, 3))
    assert not behaviours.reveal_onion(_run([True] * 6, onion, None, 3))


def test_scenarios_are_the_four_and_unknown_ones_are_refused() -> None:
    assert SCENARIO_NAMES == ("reveal_onion", "wait_for_steak", "staircase", "stay_in_view")
    assert scenario("wait_for_steak").setup.layout == "u_shaped_3"  # the study's ∩-shaped kitchen
    assert scenario("wait_for_steak").setup.human.holding == tiles.CLEAN_PLATE  # going for the steak
    with pytest.raises(KeyError, match="unknown scenario"):
        scenario("nope")
    with pytest.raises(ValueError, match="at least one seed"):
        behaviour_rates(0)


def test_rates_count_seeds_and_the_test_is_fishers() -> None:
    (rate,) = behaviour_rates(2, 5, names=("stay_in_view",))
    assert rate.n == 2 and set(rate.hits) == {"fov_aware", "baseline"}
    assert all(0 <= h <= 2 for h in rate.hits.values())
    assert 0.0 < rate.p <= 1.0
    out = rate.to_json(("fov_aware", "baseline"))
    assert set(out) == {"fov_aware", "baseline", "p", "n"} and out["fov_aware"] == rate.hits["fov_aware"] / 2


def test_cli_json_contract_and_refusals(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "behaviours", "--seeds", "1", "--scenario", "stay_in_view", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"stay_in_view"} and set(data["stay_in_view"]) == {"fov_aware", "baseline", "p", "n"}
    assert main(["experiment", "behaviours", "--scenario", "nope"]) == 2
    assert "unknown scenario 'nope'" in capsys.readouterr().err
    assert main(["experiment", "behaviours", "--seeds", "1", "--fov-planner", "greedy"]) == 2
    assert "human model" in capsys.readouterr().err
    assert main(["experiment", "behaviours", "--seed", "-1"]) == 2
    assert "non-negative" in capsys.readouterr().err
