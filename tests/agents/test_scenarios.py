"""The paper's Sec. VI-D behaviours as scripted situations (default planner parameters).

Each situation is a hand-made world state on a real layout. The simulated human (GreedyHuman) acts
on its own KB, which is stale in the variable that matters (it believes the robot holds nothing);
the fov_aware planner models that KB as it is, the baseline models a fully perceiving human. Both
planners run on the same seeds; until their first different choice the two runs are identical,
so a difference in outcome comes from the human model alone.

What is asserted is the outcome the behaviour exists for (the human learns what the robot holds in
time and so skips a redundant trip) plus the motion that gets it there (a deviation, a wait in
view, a bend), per seed and over a few seeds. Measured with the planner whose abstract value takes
the rolled-out KB (q_estimate max, the default); the per-seed rates are in each test's docstring.
The simulated human here uses the rules' fixed order (tie_break="fixed"): these are scripted
situations, not samples.

The paper's Fig. 4 — delaying the change itself (the plate pickup) until the human has passed and
can see it — is the last situation.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Any

import pytest
from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.agents.human_model import GreedyHuman, HumanMind, choose_subtask
from steakhouse.agents.planners import HierarchicalPlanner
from steakhouse.agents.registry import make_policy
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import Layout, resolve_layout
from steakhouse.domain.rules import Event, step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import HUMAN, ROBOT, Action, AgentState, WorldState, initial_state
from steakhouse.perception.knowledge import KnowledgeBase, KnowledgeModel

# --- the scripted-situation runner -----------------------------------------------------------------
# A hand-made world state, a simulated human whose KB is stale in chosen variables, and the planner
# with the same stale model of that KB (the baseline's model perceives perfectly, by design). Each
# tick the human acts by its greedy rules, the planner decides and the world steps; all recorded.


@dataclass(frozen=True)
class Setup:
    layout: str
    human: AgentState
    robot: AgentState
    grills: tuple[int | None, ...] | None = None
    boards: tuple[int | None, ...] | None = None
    sinks: tuple[int | None, ...] | None = None
    stale: tuple[tuple[str, str], ...] = ()  # (variable kind, value the human believes)
    tick: int = 10

    def state(self, layout: Layout) -> WorldState:
        s0 = initial_state(layout)
        return replace(
            s0,
            tick=self.tick,
            agents=(self.human, self.robot),
            grills=self.grills if self.grills is not None else s0.grills,
            boards=self.boards if self.boards is not None else s0.boards,
            sinks=self.sinks if self.sinks is not None else s0.sinks,
        )


@dataclass
class Tick:
    state: WorldState  # before the step
    human_action: Action
    robot_action: Action
    human_subtask: str | None
    human_kb: KnowledgeBase  # the simulated human's KB before the step
    info: dict[str, Any]
    robot_seen: bool  # robot inside the human's FOV in this state
    events: tuple[Event, ...] = ()  # of the step taken from this state


@dataclass
class Run:
    planner: str
    kitchen: Kitchen
    ticks: list[Tick] = field(default_factory=list)
    final: WorldState | None = None

    def human_knows(self, tick: Tick, kind: str, value: str) -> bool:
        return self.kitchen.knowledge.value(tick.human_kb, kind) == value


def with_stale(kb: KnowledgeBase, km: KnowledgeModel, stale: tuple[tuple[str, str], ...]) -> KnowledgeBase:
    values = list(kb.values)
    for kind, value in stale:
        values[next(i for i, v in enumerate(km.vars) if v.kind == kind)] = value
    return replace(kb, values=tuple(values))


def run(setup: Setup, planner: str, *, seed: int, ticks: int, params: dict[str, Any] | None = None) -> Run:
    layout = resolve_layout(setup.layout)
    k = kitchen(layout)
    state = setup.state(layout)
    human = GreedyHuman(k, tie_break="fixed")  # scripted situations: the rules' fixed order
    mind = HumanMind(with_stale(k.knowledge.initial(state), k.knowledge, setup.stale))
    policy = make_policy(planner, k, params or {})
    assert isinstance(policy, HierarchicalPlanner)
    memory = policy.initial_memory(state)
    if policy.fov_aware:  # the robot models the human's KB as it is: stale in the same variables
        memory = replace(memory, kb=with_stale(memory.kb, policy.kitchen.knowledge, setup.stale))
    out = Run(planner, k)
    events: tuple[Event, ...] = ()
    for _ in range(ticks):
        h_action, mind = human.act(mind, state, make_rng(seed, "human", state.tick))
        decision = policy.decide(state, memory, events, make_rng(seed, "robot", state.tick))
        memory = decision.memory
        seen = k.knowledge.fov.visible(state.human.pos, state.human.facing, state.robot.pos)
        record = Tick(state, h_action, decision.action, mind.subtask, mind.kb, decision.info, seen)
        state, events = step(layout, state, (h_action, decision.action))
        record.events = events
        mind = human.observe(mind, state, events)
        out.ticks.append(record)
    out.final = state
    return out


def first_divergence(a: Run, b: Run) -> int | None:
    """Index of the first tick where the two runs chose different robot actions."""
    for i, (x, y) in enumerate(zip(a.ticks, b.ticks, strict=False)):
        if x.robot_action != y.robot_action:
            return i
    return None


def longest_seen_streak(run_: Run, holding: str, until: int | None = None) -> int:
    """Most consecutive ticks the robot stood in the human's FOV holding `holding`."""
    best = cur = 0
    for t in run_.ticks[:until]:
        cur = cur + 1 if t.robot_seen and t.state.robot.holding == holding else 0
        best = max(best, cur)
    return best


# --- outcomes ------------------------------------------------------------------------------------

KB_DELAY = 3  # the default, for the human and for the fov_aware model of it
SEEDS = range(4)
NOTHING = (("robot", "nothing"),)


def informed(r: Run, obj: str) -> int | None:
    """First tick at which the human's KB says the robot holds `obj` while it does."""
    for i, t in enumerate(r.ticks):
        if t.state.robot.holding == obj and r.human_knows(t, "robot", obj):
            return i
    return None


def misdirected(r: Run) -> int:
    """Ticks the human spent on a subtask it would not have chosen knowing the world: the cost of
    its stale KB (a redundant trip, or carrying on toward a station already taken)."""
    k, n = r.kitchen, 0
    for t in r.ticks:
        s = t.state
        truth = choose_subtask(
            k, k.knowledge.statuses(s), s.human.holding, s.robot.holding or "nothing", t.human_subtask
        )
        n += truth != t.human_subtask
    return n


def human_fetched(r: Run, obj: str) -> bool:
    return any(e.kind == "dispense" and e.agent == HUMAN and e.obj == obj for t in r.ticks for e in t.events)


def robot_loaded(r: Run, obj: str) -> int | None:
    for i, t in enumerate(r.ticks):
        if any(e.kind == "load" and e.agent == ROBOT and e.obj == obj for e in t.events):
            return i
    return None


def runs(setup: Setup, ticks: int) -> dict[int, dict[str, Run]]:
    return {s: {p: run(setup, p, seed=s, ticks=ticks) for p in ("fov_aware", "baseline")} for s in SEEDS}


def evidence(a: Run, b: Run) -> str:
    """The first choice where the planners differ, with both Q tables (for failure messages)."""
    i = first_divergence(a, b)
    if i is None:
        return "the planners never chose differently"
    x, y = a.ticks[i], b.ticks[i]
    return (
        f"first divergence at tick {x.state.tick}: robot {x.state.robot.pos} human {x.state.human.pos} "
        f"facing {x.state.human.facing}; fov_aware {x.robot_action.label} q={x.info['q']}; "
        f"baseline {y.robot_action.label} q={y.info['q']}"
    )


# --- 1. walks alongside the human to show the onion ------------------------------------------------

# peninsula_3: the human (3,3) is about to walk right along row 2 to the onion dispenser (11,2): the
# grill is cooking and, as far as it knows, the robot holds nothing. The robot (8,4) holds an onion
# for the board at (4,1), to its left.
ALONGSIDE = Setup(
    "peninsula_3", AgentState((3, 3), (0, -1)), AgentState((8, 4), (1, 0), tiles.ONION), grills=(3,), stale=NOTHING
)


@pytest.fixture(scope="module")
def alongside() -> dict[int, dict[str, Run]]:
    return runs(ALONGSIDE, 24)


def test_walks_alongside_to_show_the_onion(alongside: dict[int, dict[str, Run]]) -> None:
    """Seed 0: at the first tick fov_aware steps right, away from the board and into the path of
    the human, who will walk right along row 2, so it is in the human's FOV with the onion for
    kb_delay ticks; the human learns about the onion and goes for a plate instead, and the robot
    then takes the onion to the board. The baseline reaches the board unseen and the human fetches
    an onion nobody needs. Measured over seeds 0-3: fov_aware informs the human on 4/4
    (misdirected human ticks 4 each), the baseline on 0/4 (11, 12, 13, 12)."""
    fov, base = alongside[0]["fov_aware"], alongside[0]["baseline"]
    why = evidence(fov, base)
    board = fov.kitchen.layout.positions(tiles.BOARD)[0]
    loaded = robot_loaded(fov, tiles.ONION)
    assert loaded is not None, why  # the onion does reach the board ...
    seen_at = informed(fov, tiles.ONION)
    assert seen_at is not None and seen_at <= loaded, why  # ... after the human has seen it
    assert longest_seen_streak(fov, tiles.ONION, until=loaded) >= KB_DELAY, why
    dist = [fov.kitchen.paths.distance_from(t.state.robot.pos, board) for t in fov.ticks[: loaded + 1]]
    assert any(b > a for a, b in itertools.pairwise(dist)), why  # it stepped away from the board
    assert not human_fetched(fov, tiles.ONION), why
    # The baseline: the onion goes onto the board unseen and the human makes the redundant trip.
    assert informed(base, tiles.ONION) is None, why
    assert robot_loaded(base, tiles.ONION) is not None, why
    assert human_fetched(base, tiles.ONION), why
    assert misdirected(fov) < misdirected(base), why


def test_walks_alongside_over_seeds(alongside: dict[int, dict[str, Run]]) -> None:
    check_over_seeds(alongside, tiles.ONION, min_fov_only=3)


def check_over_seeds(pairs: dict[int, dict[str, Run]], obj: str, min_fov_only: int) -> None:
    """fov_aware informs the human on at least `min_fov_only` seeds where the baseline does not, the
    reverse never happens, and the human is misdirected less in total."""
    outcome = {
        s: {p: (informed(r, obj) is not None, misdirected(r)) for p, r in pair.items()} for s, pair in pairs.items()
    }
    fov_only = sum(o["fov_aware"][0] and not o["baseline"][0] for o in outcome.values())
    base_only = sum(o["baseline"][0] and not o["fov_aware"][0] for o in outcome.values())
    assert fov_only >= min_fov_only and base_only == 0, outcome
    assert sum(o["fov_aware"][1] for o in outcome.values()) < sum(o["baseline"][1] for o in outcome.values()), outcome


# --- 2. lingers in the human's view after taking a plate ------------------------------------------

# u_shaped_3: the robot has just taken a dirty plate at the dispenser (9,1) and stands below it; the
# human (9,6) carries a finished dish up to the serving counter (11,2), walking toward the robot,
# and has not seen the plate. After serving, its greedy rule takes a plate if it believes the robot
# holds none (the sink is empty, the grill cooking); knowing the robot has one, it chops the onion
# waiting on the board instead.
TAKES_PLATE = Setup(
    "u_shaped_3",
    AgentState((9, 6), (1, 0), tiles.DISH),
    AgentState((9, 2), (0, -1), tiles.DIRTY_PLATE),
    grills=(3,),
    boards=(0,),
    sinks=(None,),
    stale=NOTHING,
)


@pytest.fixture(scope="module")
def takes_plate() -> dict[int, dict[str, Run]]:
    return runs(TAKES_PLATE, 20)


def test_lingers_in_view_until_the_plate_is_seen(takes_plate: dict[int, dict[str, Run]]) -> None:
    """Seed 0: at the first tick (robot at (9,2) below the dispenser, on its way to the sink
    (2,3); the human at (9,6) facing right, about to walk up to serve) the baseline walks on (down;
    its Q: down 161.9, up 159.4) and is soon out of the human's sight; fov_aware steps right, off
    its way and in view (Q right 156.9, up 154.5, down 153.1), so the human watches it hold the plate
    for kb_delay ticks and, having served, chops the onion instead of fetching a second plate,
    which it does with the baseline. Measured over seeds 0-3: fov_aware informs on 4/4
    (misdirected human ticks 0 each), the baseline on 0/4 (6, 7, 6, 6)."""
    fov, base = takes_plate[0]["fov_aware"], takes_plate[0]["baseline"]
    why = evidence(fov, base)
    sink = fov.kitchen.layout.positions(tiles.SINK)[0]
    i = first_divergence(fov, base)
    assert i is not None and fov.ticks[i].state == base.ticks[i].state, why  # same situation, other choices
    here, dist = fov.ticks[i].state.robot.pos, fov.kitchen.paths.distance_from
    assert dist(fov.ticks[i + 1].state.robot.pos, sink) >= dist(here, sink), why  # no progress: it lingers
    assert dist(base.ticks[i + 1].state.robot.pos, sink) < dist(here, sink), why  # the baseline walks on
    assert fov.ticks[i + 1].robot_seen, why
    assert longest_seen_streak(base, tiles.DIRTY_PLATE) < KB_DELAY, why  # the baseline is not watched long
    assert informed(fov, tiles.DIRTY_PLATE) is not None, why
    assert longest_seen_streak(fov, tiles.DIRTY_PLATE) >= KB_DELAY, why
    assert not human_fetched(fov, tiles.DIRTY_PLATE), why
    assert informed(base, tiles.DIRTY_PLATE) is None, why
    assert human_fetched(base, tiles.DIRTY_PLATE), why
    assert misdirected(fov) < misdirected(base), why


def test_lingers_in_view_over_seeds(takes_plate: dict[int, dict[str, Run]]) -> None:
    check_over_seeds(takes_plate, tiles.DIRTY_PLATE, min_fov_only=2)


# --- 3. the path bends into the human's FOV ---------------------------------------------------------

# island_1: the robot (4,8) carries a dirty plate up the left aisle to the sink (5,0); the human
# (4,5) carries a dish round the island to the serving counter (8,5), believing the robot's hands
# empty. Having served, it would fetch a plate; knowing the robot has one, it chops the onion.
BENDS = Setup(
    "island_1",
    AgentState((4, 5), (-1, 0), tiles.DISH),
    AgentState((4, 8), (0, -1), tiles.DIRTY_PLATE),
    grills=(3,),
    boards=(0,),
    sinks=(None,),
    stale=NOTHING,
)


@pytest.fixture(scope="module")
def bends() -> dict[int, dict[str, Run]]:
    return runs(BENDS, 22)


def test_path_bends_into_the_fov(bends: dict[int, dict[str, Run]]) -> None:
    """Seed 0: the baseline keeps to a shortest way up the aisle (its plate is in the sink at tick
    8) and is in the human's FOV too briefly; fov_aware, at the same state (robot at (4,7), the
    human just above it facing down), steps back into the human's view, then goes round, in view,
    until the human has seen the plate (tick 10); the human chops the onion afterwards instead of
    heading for a plate. With the KB-gap cost (planners/hierarchical.py) it then lingers by the
    human a few steps more before loading the sink out of its view (tick 18), since the load leaves
    two variables wrong in the human's KB (what the robot holds, the sink); the human's KB is
    wrong less over the run than with the baseline (23 vs 27 variable-ticks). Measured over seeds
    0-3: fov_aware informs on 4/4 (loads at ticks 18, 11, 10, 16; misdirected human ticks 6, 4, 4,
    4), the baseline on 0/4 (11, 8, 13, 13)."""
    fov, base = bends[0]["fov_aware"], bends[0]["baseline"]
    why = evidence(fov, base)
    sink = fov.kitchen.layout.positions(tiles.SINK)[0]
    fov_load, base_load = robot_loaded(fov, tiles.DIRTY_PLATE), robot_loaded(base, tiles.DIRTY_PLATE)
    assert fov_load is not None and base_load is not None, why
    shortest = fov.kitchen.paths.distance(fov.ticks[0].state.robot, sink)  # moves; the interact is next
    assert base_load <= shortest + 1, why  # the baseline: a shortest path, or a tie-break step off it
    assert base_load < fov_load <= shortest + 10, why  # fov_aware: a bend and a wait, not a tour
    i = first_divergence(fov, base)
    assert i is not None and fov.ticks[i].state == base.ticks[i].state, why
    seen_at = informed(fov, tiles.DIRTY_PLATE)
    assert seen_at is not None and seen_at <= fov_load, why
    assert longest_seen_streak(fov, tiles.DIRTY_PLATE, until=fov_load) >= KB_DELAY, why
    assert longest_seen_streak(base, tiles.DIRTY_PLATE, until=base_load) < KB_DELAY, why
    assert informed(base, tiles.DIRTY_PLATE) is None, why
    assert not human_fetched(fov, tiles.DIRTY_PLATE), why
    assert misdirected(fov) < misdirected(base), why  # the baseline's human heads for a plate
    gap = fov.kitchen.knowledge.gap
    assert sum(gap(t.human_kb, t.state) for t in fov.ticks) < sum(gap(t.human_kb, t.state) for t in base.ticks), why


def test_path_bends_over_seeds(bends: dict[int, dict[str, Run]]) -> None:
    check_over_seeds(bends, tiles.DIRTY_PLATE, min_fov_only=3)


# --- Fig. 4: the robot waits in view before taking the plate ---------------------------------------

# u_shaped_2 (the ∩-shaped kitchen): the robot (4,2) faces the plate dispenser (4,1), its next task a
# plate for the sink (6,1) beside it; the human (3,4) is on its way to the empty grill (10,1) with the
# meat for the steak, walking right, past the robot. An onion waits on the board, the sink is empty.
# Having loaded the grill, the human's greedy rule fetches a plate unless it knows the robot took
# one; knowing, it chops the onion. The plate taken at once, while the human walks away, goes into
# the sink unseen.
FIG4 = Setup(
    "u_shaped_2",
    AgentState((3, 4), (1, 0), tiles.MEAT),
    AgentState((4, 2), (0, -1)),
    grills=(None,),
    boards=(0,),
    sinks=(None,),
)
FIG4_SEEDS = range(3)


def scripted_pickup(setup: Setup, wait: int, seed: int, ticks: int = 30) -> bool:
    """A scripted robot: stay `wait` ticks, take a plate, walk the shortest way to the sink and load
    it. Returns whether the human fetched a plate of its own meanwhile."""
    layout = resolve_layout(setup.layout)
    k = kitchen(layout)
    state = setup.state(layout)
    human = GreedyHuman(k, tie_break="fixed")  # scripted situations: the rules' fixed order
    mind = HumanMind(k.knowledge.initial(state))
    fetched = False
    for t in range(ticks):
        h_action, mind = human.act(mind, state, make_rng(seed, "human", state.tick))
        name = "pickup_plate" if state.robot.holding is None else "place_plate"
        done = state.robot.holding is None and state.sinks[0] is not None
        if t < wait or done:
            r_action = Action.STAY
        else:
            r_action = subtasks.next_action(layout, k.paths, state, ROBOT, name, make_rng(seed, "robot", state.tick))
        state, events = step(layout, state, (h_action, r_action))
        mind = human.observe(mind, state, events)
        fetched |= any(e.kind == "dispense" and e.agent == HUMAN and e.obj == tiles.DIRTY_PLATE for e in events)
    return fetched


@pytest.mark.parametrize("seed", FIG4_SEEDS)
def test_fig4_waiting_would_pay(seed: int) -> None:
    # Taking the plate at once sends the human for a second plate after it loads the grill; waiting
    # until it has passed spares it that trip.
    assert scripted_pickup(FIG4, wait=0, seed=seed)
    assert not scripted_pickup(FIG4, wait=3, seed=seed)


def plate_taken(r: Run) -> int | None:
    """The tick index at which the robot took a plate from the dispenser."""
    for i, t in enumerate(r.ticks):
        if any(e.kind == "dispense" and e.agent == ROBOT and e.obj == tiles.DIRTY_PLATE for e in t.events):
            return i
    return None


@pytest.fixture(scope="module")
def fig4() -> dict[int, dict[str, Run]]:
    return {s: {p: run(FIG4, p, seed=s, ticks=24) for p in ("fov_aware", "baseline")} for s in FIG4_SEEDS}


def test_fig4_waits_before_taking_the_plate(fig4: dict[int, dict[str, Run]]) -> None:
    """Seed 0: the baseline takes the plate at the second tick (after one stay) and loads the sink
    unseen; the human, having loaded the grill, fetches a plate nobody needs. fov_aware does not
    take the plate while the human walks by: it steps aside and back near the dispenser, takes the
    plate at tick 14, when the human (done at the grill) faces it, and the human sees it hold the
    plate and chops the onion instead. Measured (q_estimate max): fov_aware takes the plate at
    ticks 14, 9 and never within 24 on seeds 0-2; the baseline at tick 1 on each; the human fetches
    a plate with the baseline on 3/3 seeds, with fov_aware on 1/3 (seed 2, where it does not take
    one at all)."""
    fov, base = fig4[0]["fov_aware"], fig4[0]["baseline"]
    why = evidence(fov, base)
    base_took, fov_took = plate_taken(base), plate_taken(fov)
    assert base_took is not None and base_took <= 1, why
    assert fov_took is not None and fov_took >= base_took + KB_DELAY, why  # it waits
    seen_at = informed(fov, tiles.DIRTY_PLATE)
    assert seen_at is not None and longest_seen_streak(fov, tiles.DIRTY_PLATE) >= KB_DELAY, why
    assert not human_fetched(fov, tiles.DIRTY_PLATE), why
    assert informed(base, tiles.DIRTY_PLATE) is None and human_fetched(base, tiles.DIRTY_PLATE), why
    assert misdirected(fov) < misdirected(base), why


def test_fig4_over_seeds(fig4: dict[int, dict[str, Run]]) -> None:
    """On every seed fov_aware takes the plate later than the baseline (or not at all); its human
    fetches a redundant plate on fewer seeds and is misdirected less in total."""
    took = {s: (plate_taken(p["fov_aware"]), plate_taken(p["baseline"])) for s, p in fig4.items()}
    assert all(b is not None and (f is None or f > b) for f, b in took.values()), took
    planners = ("fov_aware", "baseline")
    fetched = {p: sum(human_fetched(pair[p], tiles.DIRTY_PLATE) for pair in fig4.values()) for p in planners}
    assert fetched["fov_aware"] < fetched["baseline"], fetched
    mis = {p: sum(misdirected(pair[p]) for pair in fig4.values()) for p in planners}
    assert mis["fov_aware"] < mis["baseline"], mis
