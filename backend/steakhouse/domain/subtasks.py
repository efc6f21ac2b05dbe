"""Subtasks (contract names in docs/architecture.md): what an agent means to do next, and how it does it.

A subtask names a station kind and what the agent must hold to start it. Carrying one out means
walking the shortest path to that station (paths.py) and interacting; chopping and washing repeat
the interaction until the station is done. The participant picks subtasks in the browser, the
simulated human picks them by its greedy rules, and the planners reason over them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos
from steakhouse.domain.paths import PathTables
from steakhouse.domain.rules import Event, interact_outcome
from steakhouse.domain.state import DIRECTIONS, Action, AgentState, WorldState


@dataclass(frozen=True)
class SubtaskSpec:
    name: str
    station: str  # grid character of the target (COUNTER for place_on_counter)
    needs: str | None  # object the agent must hold to start it; None = empty hands; "*" = anything
    gives: str | None  # what the agent holds when it is done ("" = unchanged)

    def __reduce__(self) -> tuple[type[SubtaskSpec], tuple[str, str, str | None, str | None]]:
        # Pickled by its constructor (a frozen class compiled by mypyc, see steakhouse/_native.py).
        return (SubtaskSpec, (self.name, self.station, self.needs, self.gives))


SPECS: dict[str, SubtaskSpec] = {
    s.name: s
    for s in (
        SubtaskSpec("pickup_meat", tiles.MEAT_DISPENSER, None, tiles.MEAT),
        SubtaskSpec("pickup_onion", tiles.ONION_DISPENSER, None, tiles.ONION),
        SubtaskSpec("pickup_plate", tiles.PLATE_DISPENSER, None, tiles.DIRTY_PLATE),
        SubtaskSpec("chop_onion", tiles.BOARD, None, ""),
        SubtaskSpec("wash_plate", tiles.SINK, None, ""),
        SubtaskSpec("pickup_clean_plate", tiles.SINK, None, tiles.CLEAN_PLATE),
        SubtaskSpec("place_meat", tiles.GRILL, tiles.MEAT, None),
        SubtaskSpec("place_onion", tiles.BOARD, tiles.ONION, None),
        SubtaskSpec("place_plate", tiles.SINK, tiles.DIRTY_PLATE, None),
        SubtaskSpec("pickup_steak", tiles.GRILL, tiles.CLEAN_PLATE, tiles.STEAK_PLATE),
        SubtaskSpec("pickup_garnish", tiles.BOARD, tiles.STEAK_PLATE, tiles.DISH),
        SubtaskSpec("deliver_dish", tiles.SERVING, tiles.DISH, None),
        SubtaskSpec("place_on_counter", tiles.COUNTER, "*", None),
    )
}
SUBTASK_NAMES: tuple[str, ...] = tuple(SPECS)


class Progress(StrEnum):
    ACTIVE = "active"
    DONE = "done"
    FAILED = "failed"  # interacted at the station and nothing happened (e.g. grill occupied)


# The object a holding agent naturally takes where, i.e. the one "carry" subtask per held object.
CARRY: dict[str, str] = {
    tiles.MEAT: "place_meat",
    tiles.ONION: "place_onion",
    tiles.DIRTY_PLATE: "place_plate",
    tiles.CLEAN_PLATE: "pickup_steak",
    tiles.STEAK_PLATE: "pickup_garnish",
    tiles.DISH: "deliver_dish",
}
EMPTY_HANDED: tuple[str, ...] = tuple(n for n, s in SPECS.items() if s.needs is None)


def available(holding: str | None) -> list[str]:
    """Subtasks an agent holding `holding` may pick (what the participant's buttons offer)."""
    if holding is None:
        return list(EMPTY_HANDED)
    return [CARRY[holding], "place_on_counter"] if holding in CARRY else ["place_on_counter"]


def can_start(name: str, holding: str | None) -> bool:
    spec = SPECS[name]
    return (spec.needs == "*" and holding is not None) or spec.needs == holding


# What a grill, board and sink hold, by index (WorldState.grills/boards/sinks), as an agent
# believes it: the simulated human targets the station its KB says suits the subtask.
Stations = tuple[tuple[int | None, ...], tuple[int | None, ...], tuple[int | None, ...]]


def target(
    layout: Layout, paths: PathTables, state: WorldState, agent: AgentState, name: str, stations: Stations | None = None
) -> Pos | None:
    """The station tile this agent heads to for the subtask (the nearest of its kind).

    For place_on_counter, the nearest empty counter in the world; None if nothing fits. Where a
    kitchen has several grills, boards or sinks, the nearest one the subtask suits (`suitability`):
    without that, an agent holding an onion walks to the nearest board although it is taken and
    another is free, fails there, picks the same subtask again, and so on for ever (generated
    kitchens showed it; the original maps have one station of each kind, where nothing changes).
    `stations`: judge suitability by these contents instead of the world's (an agent's belief).
    """
    spec = SPECS[name]
    if spec.station == tiles.COUNTER:
        occupied = {p for p, _ in state.counters}
        candidates = tuple(p for p in layout.counters if p not in occupied and p in paths.index)
        return paths.nearest(agent, candidates)
    candidates = layout.positions(spec.station)
    if len(candidates) > 1 and spec.station in _CONTENTS:
        for tier in (0, 1):
            fitting = tuple(
                p for i, p in enumerate(candidates) if suitability(layout, state, name, i, stations) == tier
            )
            if fitting:
                return paths.nearest(agent, fitting)
    return paths.nearest(agent, candidates)


# Station kinds with contents in the state (indexed like layout.positions of the kind).
_CONTENTS = frozenset({tiles.GRILL, tiles.BOARD, tiles.SINK})


def suitability(layout: Layout, state: WorldState, name: str, i: int, stations: Stations | None = None) -> int:
    """How well station `i` of the subtask's kind suits it now: 0 it can be done there now, 1 after
    waiting (a steak still cooking, an onion still being chopped, a plate still being washed),
    2 not (the interaction would fail)."""
    station = SPECS[name].station
    grills, boards, sinks = stations or (state.grills, state.boards, state.sinks)
    if station == tiles.GRILL:
        value, done = grills[i], layout.cook_time
    elif station == tiles.BOARD:
        value, done = boards[i], layout.chop_time
    else:
        value, done = sinks[i], layout.wash_time
    if name in ("place_meat", "place_onion", "place_plate"):
        return 0 if value is None else 2
    if name in ("chop_onion", "wash_plate"):
        return 0 if value is not None and value < done else 2
    # pickup_steak, pickup_garnish, pickup_clean_plate: what the station makes
    if value is None:
        return 2
    return 0 if value >= done else 1


def next_action(
    layout: Layout,
    paths: PathTables,
    state: WorldState,
    who: int,
    name: str,
    rng: np.random.Generator,
    stations: Stations | None = None,
) -> Action:
    """The next low-level action of subtask `name` for agent `who` (seeded tie-breaks);
    `stations` as in `target`.

    Everything but the draws is a pure function of (state, who, name), so it is worked out once
    (`action_plan`, memoised per layout in `paths.memo`); `draw_action` makes the draws."""
    return draw_action(action_plan(layout, paths, state, who, name, stations), rng)


def action_plan(
    layout: Layout, paths: PathTables, state: WorldState, who: int, name: str, stations: Stations | None = None
) -> ActionPlan:
    """next_action's deterministic part for (state, who, name[, stations]), memoised per layout."""
    key = (state, who, name) if stations is None else (state, who, name, stations)
    memo = paths.memo
    plan = memo.get(key)
    if plan is None:
        if len(memo) >= PLAN_LIMIT:
            memo.clear()  # bounded: a long-running server must not grow without end
        plan = memo[key] = _plan(layout, paths, state, who, name, stations)
    return plan


def draw_action(plan: ActionPlan, rng: np.random.Generator) -> Action:
    """next_action's seeded draws on its deterministic part (always in the same order and under
    the same conditions)."""
    options, aside, moves, waits = plan
    if not options:
        return Action.STAY
    if options[0] == Action.INTERACT:
        # In place but the partner wants this very tile (it faces us), or we can only wait here
        # while the partner is close: half the time, step aside, so a station with a single
        # access tile cannot deadlock the two agents.
        if aside and rng.random() < 0.5 and moves:
            return moves[int(rng.integers(len(moves)))]
        return Action.INTERACT
    # Stalled: the partner stands on every shortest way on (often each agent on the other's
    # path), so no move makes progress and both could wait forever: half the time, step aside.
    if aside and rng.random() < 0.5 and moves:
        return moves[int(rng.integers(len(moves)))]
    i = int(rng.integers(len(options))) if len(options) > 1 else 0
    # Two agents heading for the same tile would collide forever if both insisted; when the
    # partner faces our next tile, wait half the time (seeded), so one of them goes first.
    if waits[i] and rng.random() < 0.5:
        return Action.STAY
    return options[i]


PLAN_LIMIT = 5_000
ActionPlan = tuple[tuple[Action, ...], bool, tuple[Action, ...], tuple[bool, ...]]


def _plan(
    layout: Layout, paths: PathTables, state: WorldState, who: int, name: str, stations: Stations | None = None
) -> ActionPlan:
    """next_action's deterministic part: (the best actions toward the goal, () if there is
    none; whether to step aside half the time; the moves for stepping aside; per best action,
    whether to wait half the time because the partner faces its destination)."""
    agent = state.agents[who]
    goal = target(layout, paths, state, agent, name, stations)
    if goal is None:
        return (), False, (), ()
    partner = state.agents[1 - who]
    options = tuple(paths.best_actions(agent, goal, blocked=partner.pos))
    if options == (Action.INTERACT,):
        near = abs(partner.pos[0] - agent.pos[0]) + abs(partner.pos[1] - agent.pos[1]) <= 2
        blocking = partner.faced == agent.pos or (near and not _would_change(layout, state, who))
        return options, blocking, _aside(layout, agent, partner) if blocking else (), (False,)
    stalled = _stalled(paths, agent, goal, options[0], partner.pos)
    moves = _aside(layout, agent, partner) if stalled else ()
    waits = []
    for choice in options:
        d = DIRECTIONS[choice]
        dest = (agent.pos[0] + d[0], agent.pos[1] + d[1])
        waits.append(partner.faced == dest and dest != agent.pos)
    return options, stalled, moves, tuple(waits)


def _aside(layout: Layout, agent: AgentState, partner: AgentState) -> tuple[Action, ...]:
    """The moves that step aside (into a free floor tile)."""
    return tuple(a for a, d in DIRECTIONS.items() if _free(layout, agent.pos, d, partner.pos))


def _would_change(layout: Layout, state: WorldState, who: int) -> bool:
    return interact_outcome(layout, state, who) != "bump"


def _stalled(paths: PathTables, agent: AgentState, goal: Pos, best: Action, blocked: Pos) -> bool:
    """Even the best move leaves the distance to the goal unchanged (only the partner can cause
    that: without it, a shortest path always has a next step)."""
    d = DIRECTIONS[best]
    nxt = (agent.pos[0] + d[0], agent.pos[1] + d[1])
    pos = nxt if paths.layout.walkable(nxt) and nxt != blocked else agent.pos
    return paths.distance_at(pos, d, goal) >= paths.distance(agent, goal)


def _free(layout: Layout, pos: Pos, d: Pos, other: Pos) -> bool:
    nxt = (pos[0] + d[0], pos[1] + d[1])
    return layout.walkable(nxt) and nxt != other


def progress(
    layout: Layout,
    before: WorldState,
    after: WorldState,
    who: int,
    name: str,
    action: Action,
    events: tuple[Event, ...],
) -> Progress:
    """Whether the subtask is still going, finished, or failed after one step."""
    spec = SPECS[name]
    mine = [e for e in events if e.agent == who]
    if action != Action.INTERACT or not mine:
        return Progress.ACTIVE
    kind = mine[0].kind
    if kind == "bump":
        faced = after.agents[who].faced
        return Progress.FAILED if layout.tile(faced) == spec.station else Progress.ACTIVE
    if name == "chop_onion":
        return Progress.DONE if kind == "chop_done" else Progress.ACTIVE if kind == "chop" else Progress.FAILED
    if name == "wash_plate":
        return Progress.DONE if kind == "wash_done" else Progress.ACTIVE if kind == "rinse" else Progress.FAILED
    held = after.agents[who].holding
    if spec.gives == held and before.agents[who].holding != held:
        return Progress.DONE
    return Progress.FAILED
