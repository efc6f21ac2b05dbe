"""The hierarchical planners (fov_aware, baseline): determinism, memory codec, the anytime budget,
parameter validation, the belief over the human's subtask, and the modelled human KB.

Parameters are kept small (few rollouts, short horizons) so the file runs in seconds; behaviour
at default parameters is measured in bench/planner.py, not asserted here.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from pydantic import ValidationError
from steakhouse.agents.base import Budget
from steakhouse.agents.belief import INFEASIBLE, NAMES, feasible, prior
from steakhouse.agents.belief import update as update_belief
from steakhouse.agents.context import kitchen
from steakhouse.agents.planners import HierarchicalPlanner, PlannerConfig, PlannerMemory
from steakhouse.agents.registry import make_policy
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.rules import step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import ACTIONS, ROBOT, Action, AgentState, WorldState, initial_state
from steakhouse.sim.episode import run_episode

PRACTICE = resolve_layout("practice")  # one grill, board and sink; floor x 2..7, y 1..4
K = kitchen(PRACTICE)
SMALL = {"n_rollouts": 2, "rollout_depth": 3, "abstract_depth": 4}
PLANNERS = ("fov_aware", "baseline")


def planner(name: str, **params: object) -> HierarchicalPlanner:
    policy = make_policy(name, K, {**SMALL, **params})
    assert isinstance(policy, HierarchicalPlanner)
    return policy


def index(name: str) -> int:
    return NAMES.index(name)


def world(
    human: AgentState,
    robot: AgentState,
    *,
    grill: int | None = None,
    board: int | None = None,
    sink: int | None = None,
    tick: int = 5,
) -> WorldState:
    return replace(
        initial_state(PRACTICE), tick=tick, agents=(human, robot), grills=(grill,), boards=(board,), sinks=(sink,)
    )


# --- determinism -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", PLANNERS)
@pytest.mark.parametrize("layout_name", ["practice", "island_1"])
def test_same_seed_same_episode(name: str, layout_name: str) -> None:
    k = kitchen(resolve_layout(layout_name))
    runs = []
    for policy in (make_policy(name, k, SMALL), make_policy(name, k, SMALL)):  # fresh caches
        runs.append(run_episode(k, policy, seed=3, horizon=60, record=True))
    warm = make_policy(name, k, SMALL)
    run_episode(k, warm, seed=11, horizon=60)  # a warm abstract-value cache must not matter
    runs.append(run_episode(k, warm, seed=3, horizon=60, record=True))
    actions = [[(t["human_action"], t["robot_action"]) for t in r.trajectory or []] for r in runs]
    assert len(actions[0]) == 60
    assert actions[0] == actions[1] == actions[2]
    assert runs[0].digest == runs[1].digest == runs[2].digest
    # ... and the per-decision diagnostics replay too (belief, Q values); cache counters differ
    # with a warm cache by design.
    keep = ("belief", "believed", "q", "rounds", "robot_plan", "model_kb_gap")
    infos = [[{key: t["robot_info"][key] for key in keep} for t in r.trajectory or []] for r in runs]
    assert infos[0] == infos[1] == infos[2]


@pytest.mark.parametrize("name", PLANNERS)
def test_different_seeds_differ(name: str) -> None:
    # Guards the determinism test against a planner that ignores its RNG altogether.
    digests = {run_episode(K, planner(name), seed=s, horizon=60).digest for s in range(4)}
    assert len(digests) > 1


# --- memory ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", PLANNERS)
def test_memory_round_trip(name: str) -> None:
    p = planner(name)
    state = initial_state(PRACTICE)
    memory = p.initial_memory(state)
    events: tuple = ()
    for tick in range(12):  # a memory with a non-trivial KB, belief and streaks
        decision = p.decide(state, memory, events, make_rng(0, "robot", tick))
        memory = decision.memory
        state, events = step(PRACTICE, state, (Action.RIGHT if tick < 4 else Action.DOWN, decision.action))
    restored = PlannerMemory.from_dict(json.loads(json.dumps(memory.to_dict())))
    assert restored == memory
    a = p.decide(state, memory, events, make_rng(0, "robot", 12))
    b = p.decide(state, restored, events, make_rng(0, "robot", 12))
    assert a.action == b.action and a.memory == b.memory
    assert a.info["q"] == b.info["q"] and a.info["belief"] == b.info["belief"]


# --- budget ----------------------------------------------------------------------------------------


class StepClock:
    """A fake clock: every read advances it by `step` seconds."""

    def __init__(self, step: float) -> None:
        self.step, self.now, self.reads = step, 0.0, 0

    def __call__(self) -> float:
        self.now += self.step
        self.reads += 1
        return self.now


def busy_state() -> WorldState:
    return world(AgentState((3, 2), (1, 0)), AgentState((6, 3), (0, 1), tiles.ONION), grill=2)


@pytest.mark.parametrize("name", PLANNERS)
@pytest.mark.parametrize(("seconds", "rounds"), [(2.5, 2), (4.5, 4), (100.0, 8)])
def test_budget_stops_after_the_rounds_that_fit(name: str, seconds: float, rounds: int) -> None:
    # The deadline is read once when set (t=1, so it ends at 1 + seconds), once before the first
    # round (t=2: a budget already spent skips the rounds) and once after each round (t=3, ...).
    p = planner(name, n_rollouts=8)
    state = busy_state()
    clock = StepClock(1.0)
    decision = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), Budget(seconds, clock))
    assert decision.info["rounds"] == rounds
    assert decision.info["budget_hit"] is (rounds < 8)
    assert decision.info["rollouts"] == rounds * len(ACTIONS) * len(decision.info["believed"])
    assert clock.reads == 2 + rounds  # the planner reads no other clock


@pytest.mark.parametrize("name", PLANNERS)
def test_max_rollouts_caps_the_rounds(name: str) -> None:
    p = planner(name, n_rollouts=8)
    state = busy_state()
    decision = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), Budget(max_rollouts=3))
    assert decision.info["rounds"] == 3
    assert decision.info["budget_hit"] is False  # a cap is a setting, not a missed deadline


@pytest.mark.parametrize("name", PLANNERS)
@pytest.mark.parametrize("seconds", [0.5, 0.0, -1.0])
def test_tiny_budget_never_raises(name: str, seconds: float) -> None:
    p = planner(name)
    state = busy_state()
    decision = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), Budget(seconds, StepClock(1.0)))
    assert decision.action in ACTIONS
    assert isinstance(decision.memory, PlannerMemory)
    assert decision.info["budget_hit"] in (True, False)
    # The diagnostics are stored as JSON (PostgreSQL JSONB refuses NaN and infinities).
    json.dumps(decision.info, allow_nan=False)


@pytest.mark.parametrize("name", PLANNERS)
def test_expired_budget_gives_the_fallback(name: str) -> None:
    state = busy_state()
    outcomes = []
    for seconds in (0.5, 0.0, -1.0):
        p = planner(name)
        d = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), Budget(seconds, StepClock(1.0)))
        # The fallback is the next step of the robot's plan (the onion to the board), made with
        # the decision's RNG untouched by rollouts.
        plan_step = subtasks.next_action(PRACTICE, K.paths, state, ROBOT, d.info["robot_plan"], make_rng(0, "robot", 5))
        outcomes.append((d.info["rounds"], d.info["budget_hit"], d.action == plan_step))
    assert outcomes == [(0, True, True)] * 3


def test_budget_ms_from_config_uses_the_callers_clock() -> None:
    p = planner("fov_aware", n_rollouts=8, budget_ms=2500.0)
    state = busy_state()
    decision = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), Budget(clock=StepClock(1.0)))
    assert decision.info["rounds"] == 2 and decision.info["budget_hit"] is True
    # The caller's time left cuts the configured budget, never extends it.
    decision = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), Budget(1.5, StepClock(1.0)))
    assert decision.info["rounds"] == 1
    decision = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), Budget(100.0, StepClock(1.0)))
    assert decision.info["rounds"] == 2
    # Without a clock the configured budget cannot be measured and every round runs.
    decision = p.decide(state, p.initial_memory(state), (), make_rng(0, "robot", 5), None)
    assert decision.info["rounds"] == 8 and decision.info["budget_hit"] is False


# --- configuration ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"n_rollout": 4}, "n_rollout"),  # a typo is an error, never a silent default
        ({"n_rollouts": 0}, "n_rollouts"),
        ({"rollout_depth": 33}, "rollout_depth"),
        ({"explore": 1.5}, "explore"),
        ({"gamma": 0}, "gamma"),
        ({"kb_delay": 0}, "kb_delay"),
        ({"fov_degrees": 400}, "fov_degrees"),
        ({"belief_threshold": 1.0}, "belief_threshold"),
        ({"budget_ms": -5}, "budget_ms"),
        ({"q_estimate": "median"}, "q_estimate"),
        ({"rewards": {"delivr": 100}}, "delivr"),
        ({"rewards": {"deliver": "lots"}}, "deliver"),
    ],
)
@pytest.mark.parametrize("name", PLANNERS)
def test_bad_parameters_name_the_field(name: str, params: dict, field: str) -> None:
    # A bad value is pydantic's error with its location; an unknown key is refused before
    # pydantic sees it, with a did-you-mean (ValueError) — either way the field is named.
    with pytest.raises((ValidationError, ValueError)) as info:
        make_policy(name, K, params)
    if isinstance(info.value, ValidationError):
        locs = [".".join(str(x) for x in e["loc"]) for e in info.value.errors()]
        assert any(field in loc for loc in locs), locs
    assert field in str(info.value)


def test_parameters_are_applied() -> None:
    cfg = PlannerConfig.from_params({"n_rollouts": 7, "rewards": {"deliver": 50}})
    assert cfg.n_rollouts == 7 and cfg.rewards.deliver == 50 and cfg.rewards.garnish == 20
    assert planner("fov_aware", n_rollouts=5).cfg.n_rollouts == 5


# --- belief ----------------------------------------------------------------------------------------


def test_infeasible_subtask_gets_no_belief() -> None:
    # The grill is cooking and the (modelled) human knows it: fetching meat makes no sense.
    state = world(AgentState((4, 3), (1, 0)), AgentState((2, 1), (0, -1)), grill=3)
    for name in PLANNERS:
        memory = planner(name).initial_memory(state)
        b = np.asarray(memory.belief)
        assert b[index("pickup_meat")] < 1e-5
        assert b[index("pickup_onion")] > 0.2 and b[index("pickup_plate")] > 0.2
        assert b[index("chop_onion")] < 1e-5  # nothing on the board
        assert abs(b.sum() - 1) < 1e-9


def test_infeasible_stays_near_zero_after_motion_toward_it() -> None:
    # Walking toward the meat dispenser does not revive pickup_meat while the KB says cooking.
    kb = K.knowledge.statuses(world(AgentState((6, 2), (0, 1)), AgentState((2, 1), (0, -1)), grill=3))
    ok = feasible(K, kb, None)
    before = AgentState((6, 2), (0, 1))
    after_state = world(AgentState((6, 3), (0, 1)), AgentState((2, 1), (0, -1)), grill=3)
    b = update_belief(K, prior(ok, 0.01), kb, before, after_state, prior_mix=0.7, floor=0.01)
    assert b[index("pickup_meat")] < 1e-5


def test_moving_toward_a_station_raises_its_belief() -> None:
    # Empty kitchen: meat, onion and plate are all feasible. Stepping down from (6,2) to (6,3)
    # brings the human closer to the meat dispenser (8,4) only (the onion (6,0) and the plates
    # (8,2) get farther).
    robot = AgentState((2, 1), (0, -1))
    before = AgentState((6, 2), (0, 1))
    state = world(AgentState((6, 3), (0, 1)), robot)
    kb = K.knowledge.statuses(state)
    b0 = prior(feasible(K, kb, None), 0.01)
    b1 = update_belief(K, b0, kb, before, state, prior_mix=0.7, floor=0.01)
    for name in ("pickup_onion", "pickup_plate"):
        assert b1[index(name)] < b0[index(name)]
    assert b1[index("pickup_meat")] > b0[index("pickup_meat")]
    assert int(np.argmax(b1)) == index("pickup_meat")
    # A second step the same way raises it further.
    b2 = update_belief(
        K, b1, kb, AgentState((6, 3), (0, 1)), world(AgentState((7, 3), (1, 0)), robot), prior_mix=0.7, floor=0.01
    )
    assert b2[index("pickup_meat")] > b1[index("pickup_meat")]


def test_belief_resets_to_prior_when_the_hands_change() -> None:
    robot = AgentState((2, 1), (0, -1))
    kb = K.knowledge.statuses(world(AgentState((7, 4), (1, 0)), robot))
    peaked = np.full(len(NAMES), INFEASIBLE)
    peaked[index("pickup_meat")] = 1.0
    after = world(AgentState((7, 4), (1, 0), tiles.MEAT), robot)
    b = update_belief(K, peaked / peaked.sum(), kb, AgentState((7, 4), (1, 0)), after, prior_mix=0.7, floor=0.01)
    expected = prior(feasible(K, kb, tiles.MEAT), 0.01)
    np.testing.assert_allclose(b, expected)
    # Holding meat with an empty grill: carrying it there is the likeliest; nothing empty-handed.
    assert int(np.argmax(b)) == index("place_meat")
    assert b[index("pickup_onion")] < 1e-5 and b[index("pickup_meat")] < 1e-5


def test_planner_belief_follows_the_human() -> None:
    # Through the planner's own memory: a human walking to the meat dispenser for 3 ticks.
    p = planner("fov_aware")
    robot = AgentState((2, 1), (0, -1))
    state = world(AgentState((4, 2), (1, 0)), robot)
    memory = p.initial_memory(state)
    start = memory.belief[index("pickup_meat")]
    for tick, move in enumerate((Action.RIGHT, Action.RIGHT, Action.DOWN)):
        state, events = step(PRACTICE, state, (move, Action.STAY))
        memory = p.decide(state, memory, events, make_rng(0, "robot", tick)).memory
    assert memory.belief[index("pickup_meat")] > start
    assert max(range(len(NAMES)), key=lambda i: memory.belief[i]) == index("pickup_meat")


# --- the modelled human KB -------------------------------------------------------------------------


def test_baseline_kb_is_the_world_fov_aware_lags() -> None:
    # The robot puts meat on the grill (8,3) behind the human's back (the human at (3,3) faces
    # left): the world changes in two variables (grill, robot_holding), which only the baseline's
    # fully perceiving human model knows at once.
    before = world(AgentState((3, 3), (-1, 0)), AgentState((7, 3), (1, 0), tiles.MEAT))
    planners = {name: planner(name) for name in PLANNERS}
    memories = {name: p.initial_memory(before) for name, p in planners.items()}
    state, events = step(PRACTICE, before, (Action.STAY, Action.INTERACT))
    assert state.grills == (1,) and state.robot.holding is None  # loaded, and cooked one tick
    truth = K.knowledge.statuses(state)
    infos = {}
    for name, p in planners.items():
        d = p.decide(state, memories[name], events, make_rng(0, "robot", state.tick))
        memories[name], infos[name] = d.memory, d.info
    assert memories["baseline"].kb.values == truth and infos["baseline"]["model_kb_gap"] == 0
    assert infos["fov_aware"]["model_kb_gap"] == 2
    assert K.knowledge.value(memories["fov_aware"].kb, "grill") == "empty"
    # The human turns and walks toward the grill: after kb_delay (3) ticks looking at it, the
    # modelled KB catches up; not before.
    gaps = []
    for tick in range(3):
        state, events = step(PRACTICE, state, (Action.RIGHT, Action.STAY))
        d = planners["fov_aware"].decide(state, memories["fov_aware"], events, make_rng(0, "robot", state.tick))
        memories["fov_aware"] = d.memory
        gaps.append(d.info["model_kb_gap"])
        base = planners["baseline"].decide(state, memories["baseline"], events, make_rng(0, "robot", state.tick))
        memories["baseline"] = base.memory
        assert base.info["model_kb_gap"] == 0, tick
    assert gaps == [2, 2, 0]
    assert memories["fov_aware"].kb.values == K.knowledge.statuses(state)


# --- the abstract value sees the rolled-out KB ----------------------------------------------------

# The human carries meat to the empty grill (8,3); an onion waits on the board, the sink is empty and
# the robot holds a dirty plate. Knowing that plate, the human's next choice is to chop; believing
# the robot's hands empty, it fetches a second plate nobody needs.
CARRYING_MEAT = world(AgentState((5, 3), (1, 0), tiles.MEAT), AgentState((3, 2), (0, -1), tiles.DIRTY_PLATE), board=0)


def kb_with_robot(robot_holding: str) -> tuple[str, ...]:
    values = K.knowledge.statuses(CARRYING_MEAT)
    return (*values[:-1], robot_holding)


def test_the_next_choice_is_made_on_the_kb() -> None:
    valuer = planner("fov_aware").valuer
    informed = valuer.next_choice(kb_with_robot(tiles.DIRTY_PLATE), tiles.MEAT, "place_meat")
    stale = valuer.next_choice(kb_with_robot("nothing"), tiles.MEAT, "place_meat")
    # Its own load is in its KB (the grill is no longer empty), so neither fetches meat.
    assert informed == ("chop_onion",)
    assert stale == ("pickup_plate",)


def test_a_stale_kb_costs_a_redundant_trip_in_the_value() -> None:
    valuer = planner("fov_aware", abstract_depth=8).valuer
    informed = valuer.value(CARRYING_MEAT, "place_meat", ("chop_onion",))
    stale = valuer.value(CARRYING_MEAT, "place_meat", ("pickup_plate",))
    world_only = valuer.value(CARRYING_MEAT, "place_meat")
    assert stale < informed
    assert world_only == informed  # with the KB matching the world the human chooses the same


def test_tied_next_choices_are_averaged() -> None:
    valuer = planner("fov_aware", abstract_depth=8).valuer
    a = valuer.value(CARRYING_MEAT, "place_meat", ("chop_onion",))
    b = valuer.value(CARRYING_MEAT, "place_meat", ("pickup_plate",))
    both = valuer.value(CARRYING_MEAT, "place_meat", ("chop_onion", "pickup_plate"))
    assert min(a, b) <= both <= max(a, b)


def test_the_baseline_values_the_world() -> None:
    # Its modelled human perceives everything: no KB-derived next choice enters its values.
    base = planner("baseline")
    memory = base.initial_memory(CARRYING_MEAT)
    base.decide(CARRYING_MEAT, memory, (), make_rng(0, "robot", 5))
    assert all(key[-1] is None for key in base.valuer.cache)


@pytest.mark.parametrize("estimate", ["mean", "max"])
def test_both_q_estimates_decide(estimate: str) -> None:
    p = planner("fov_aware", q_estimate=estimate, n_rollouts=3)
    d = p.decide(CARRYING_MEAT, p.initial_memory(CARRYING_MEAT), (), make_rng(0, "robot", 5))
    assert d.info["rounds"] == 3 and d.action in ACTIONS
    assert all(np.isfinite(v) for v in d.info["q"].values())


def test_mean_q_is_the_average_of_the_rounds() -> None:
    """max >= mean for every action, equal when there is one round."""
    qs = {}
    for estimate in ("mean", "max"):
        p = planner("fov_aware", q_estimate=estimate, n_rollouts=3)
        qs[estimate] = p.decide(CARRYING_MEAT, p.initial_memory(CARRYING_MEAT), (), make_rng(0, "robot", 5)).info["q"]
    assert all(qs["max"][a] >= qs["mean"][a] - 1e-3 for a in qs["mean"])
    assert any(qs["max"][a] > qs["mean"][a] + 1e-3 for a in qs["mean"])


# --- the cost of the misperception left at s' -------------------------------------------------------


@pytest.mark.parametrize("name", PLANNERS)
def test_the_kb_gap_at_s_prime_is_charged_to_the_value(name: str) -> None:
    # The robot loads the grill behind the human's back (as above): the modelled KB is wrong in two
    # variables (grill, robot_holding) and stays so through a one-step rollout (the human needs
    # kb_delay ticks of looking). So every action's Q drops by γ · kb_gap_cost · 2 for fov_aware;
    # the baseline's modelled KB is the world, so its Q does not move.
    before = world(AgentState((3, 3), (-1, 0)), AgentState((7, 3), (1, 0), tiles.MEAT))
    state, events = step(PRACTICE, before, (Action.STAY, Action.INTERACT))
    qs = {}
    for cost in (0.0, 2.0):
        p = planner(name, kb_gap_cost=cost, rollout_depth=1, n_rollouts=1)
        d = p.decide(state, p.initial_memory(before), events, make_rng(0, "robot", state.tick))
        qs[cost] = d.info["q"]
        assert d.info["model_kb_gap"] == (2 if name == "fov_aware" else 0)
    drop = 0.97 * 2.0 * 2 if name == "fov_aware" else 0.0
    assert qs[0.0].keys() == qs[2.0].keys() and len(qs[0.0]) == len(ACTIONS)
    for a, q in qs[0.0].items():
        assert qs[2.0][a] == pytest.approx(q - drop, abs=2e-3), a
