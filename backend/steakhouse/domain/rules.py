"""The transition: `step(layout, state, actions) -> (state, events)`, pure and deterministic.

Description: two agents (human 0, robot 1) act at once; each takes up/down/left/right/stay/interact.
Moving toward a tile that is not floor only turns the agent to face it. Interact acts on the faced
tile (counter: drop / pick up / swap; dispenser: take; sink, grill, board, serving: see below).

Collisions (deterministic): the two moves are proposed together. If both would end on the same tile,
or would swap tiles, neither moves (both still turn). Moving onto the tile the other agent leaves in
the same tick is allowed. Interactions are applied human first, then robot, so when both act on one
station in a tick the human's interaction happens first and the robot acts on its result.

Episode end: when `state.done` (all orders delivered). The horizon lives outside (sim / server).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos
from steakhouse.domain.state import DIRECTIONS, HUMAN, ROBOT, Action, AgentState, WorldState


@dataclass(frozen=True, slots=True)
class Event:
    """Something that happened in a step. kind is one of:
    pickup, drop, swap, dispense, load (put into a station), rinse, wash_done, chop, chop_done,
    plate_steak, garnish, deliver, steak_ready, bump (interact that did nothing)."""

    kind: str
    agent: int | None  # None for things that happen by themselves (steak_ready)
    obj: str | None = None
    pos: Pos | None = None

    def __init__(self, kind: str, agent: int | None, obj: str | None = None, pos: Pos | None = None) -> None:
        # Written out as AgentState's (domain/state.py): compiled, it runs as C.
        _set = object.__setattr__  # frozen
        _set(self, "kind", kind)
        _set(self, "agent", agent)
        _set(self, "obj", obj)
        _set(self, "pos", pos)

    def __reduce__(self) -> tuple[type[Event], tuple[str, int | None, str | None, Pos | None]]:
        # Pickled by its constructor (a frozen class compiled by mypyc, see steakhouse/_native.py).
        return (Event, (self.kind, self.agent, self.obj, self.pos))


def event_to_dict(event: Event) -> dict[str, Any]:
    return {
        "kind": event.kind,
        "agent": event.agent,
        "obj": event.obj,
        "pos": list(event.pos) if event.pos is not None else None,
    }


def event_from_dict(d: Mapping[str, Any]) -> Event:
    pos = d.get("pos")
    agent = d.get("agent")
    return Event(
        str(d["kind"]), None if agent is None else int(agent), d.get("obj"), (int(pos[0]), int(pos[1])) if pos else None
    )


def _index(layout: Layout, char: str, pos: Pos) -> int:
    return layout.positions(char).index(pos)


def _set(values: tuple[int | None, ...], i: int, value: int | None) -> tuple[int | None, ...]:
    return (*values[:i], value, *values[i + 1 :])


def _holding(state: WorldState, who: int, obj: str | None) -> tuple[AgentState, AgentState]:
    """Both agents, `who` now holding `obj`."""
    agent = state.agents[who]
    changed = AgentState(agent.pos, agent.facing, obj)
    return (changed, state.agents[1]) if who == HUMAN else (state.agents[0], changed)


def _with(
    state: WorldState,
    agents: tuple[AgentState, AgentState] | None = None,
    *,
    grills: tuple[int | None, ...] | None = None,
    boards: tuple[int | None, ...] | None = None,
    sinks: tuple[int | None, ...] | None = None,
    counters: tuple[tuple[Pos, str], ...] | None = None,
    delivered: int | None = None,
) -> WorldState:
    """dataclasses.replace for the fields an interaction changes (None: unchanged), built
    directly: replace is interpreted and slow, and rollouts interact at every other step."""
    return WorldState(
        state.tick,
        state.agents if agents is None else agents,
        state.grills if grills is None else grills,
        state.boards if boards is None else boards,
        state.sinks if sinks is None else sinks,
        state.counters if counters is None else counters,
        state.delivered if delivered is None else delivered,
        state.orders,
    )


def _move(layout: Layout, state: WorldState, actions: tuple[Action, Action]) -> tuple[AgentState, AgentState]:
    # Both agents written out (no per-call lists): every rollout step of the planners comes here.
    human, robot = state.agents
    h0, r0 = human.pos, robot.pos
    hf, rf = human.facing, robot.facing
    hp, rp = h0, r0
    floor = layout.walkable
    d = DIRECTIONS.get(actions[0])
    if d is not None:
        hf = d
        target = (h0[0] + d[0], h0[1] + d[1])
        if floor(target):
            hp = target
    d = DIRECTIONS.get(actions[1])
    if d is not None:
        rf = d
        target = (r0[0] + d[0], r0[1] + d[1])
        if floor(target):
            rp = target
    if hp == r0 and rp == h0:  # swap
        hp, rp = h0, r0
    # Same destination: whoever moved is held back; repeat since a revert can cause a new clash.
    while hp == rp:
        if hp != h0:
            hp = h0
        if rp != r0:
            rp = r0
    return AgentState(hp, hf, human.holding), AgentState(rp, rf, robot.holding)


def _interact(layout: Layout, state: WorldState, who: int, events: list[Event]) -> WorldState:
    agent = state.agents[who]
    target = agent.faced
    ch = layout.tile(target)
    held = agent.holding

    if ch == tiles.COUNTER:
        on = state.counter_at(target)
        rest = tuple(c for c in state.counters if c[0] != target)
        if held is not None and on is None:
            events.append(Event("drop", who, held, target))
            return _with(state, _holding(state, who, None), counters=tuple(sorted((*rest, (target, held)))))
        if held is None and on is not None:
            events.append(Event("pickup", who, on, target))
            return _with(state, _holding(state, who, on), counters=rest)
        if held is not None and on is not None:
            events.append(Event("swap", who, held, target))
            return _with(state, _holding(state, who, on), counters=tuple(sorted((*rest, (target, held)))))
    elif ch in tiles.DISPENSED:
        if held is None:
            obj = tiles.DISPENSED[ch]
            events.append(Event("dispense", who, obj, target))
            return _with(state, _holding(state, who, obj))
    elif ch == tiles.SINK:
        i = _index(layout, ch, target)
        rinses = state.sinks[i]
        if held == tiles.DIRTY_PLATE and rinses is None:
            events.append(Event("load", who, held, target))
            return _with(state, _holding(state, who, None), sinks=_set(state.sinks, i, 0))
        if held is None and rinses is not None and rinses < layout.wash_time:
            rinses += 1
            events.append(Event("wash_done" if rinses >= layout.wash_time else "rinse", who, None, target))
            return _with(state, sinks=_set(state.sinks, i, rinses))
        if held is None and rinses is not None:
            events.append(Event("pickup", who, tiles.CLEAN_PLATE, target))
            return _with(state, _holding(state, who, tiles.CLEAN_PLATE), sinks=_set(state.sinks, i, None))
    elif ch == tiles.GRILL:
        i = _index(layout, ch, target)
        cooked = state.grills[i]
        if held == tiles.MEAT and cooked is None:
            events.append(Event("load", who, held, target))
            return _with(state, _holding(state, who, None), grills=_set(state.grills, i, 0))
        if held == tiles.CLEAN_PLATE and cooked is not None and cooked >= layout.cook_time:
            events.append(Event("plate_steak", who, tiles.STEAK_PLATE, target))
            return _with(state, _holding(state, who, tiles.STEAK_PLATE), grills=_set(state.grills, i, None))
    elif ch == tiles.BOARD:
        i = _index(layout, ch, target)
        chops = state.boards[i]
        if held == tiles.ONION and chops is None:
            events.append(Event("load", who, held, target))
            return _with(state, _holding(state, who, None), boards=_set(state.boards, i, 0))
        if held is None and chops is not None and chops < layout.chop_time:
            chops += 1
            events.append(Event("chop_done" if chops >= layout.chop_time else "chop", who, None, target))
            return _with(state, boards=_set(state.boards, i, chops))
        if held == tiles.STEAK_PLATE and chops is not None and chops >= layout.chop_time:
            events.append(Event("garnish", who, tiles.DISH, target))
            return _with(state, _holding(state, who, tiles.DISH), boards=_set(state.boards, i, None))
    elif ch == tiles.SERVING and held == tiles.DISH and state.orders_left > 0:
        events.append(Event("deliver", who, tiles.DISH, target))
        return _with(state, _holding(state, who, None), delivered=state.delivered + 1)
    events.append(Event("bump", who, held, target))
    return state


def interact_outcome(layout: Layout, state: WorldState, who: int) -> str:
    """The kind of event an interact by `who` would cause now ("bump" when nothing happens)."""
    events: list[Event] = []
    _interact(layout, state, who, events)
    return events[0].kind


def step(layout: Layout, state: WorldState, actions: tuple[Action, Action]) -> tuple[WorldState, tuple[Event, ...]]:
    """Advance one timestep. `actions` = (human action, robot action)."""
    events: list[Event] = []
    state = WorldState(
        state.tick,
        _move(layout, state, actions),
        state.grills,
        state.boards,
        state.sinks,
        state.counters,
        state.delivered,
        state.orders,
    )
    for who in (HUMAN, ROBOT):
        if actions[who] == Action.INTERACT:
            state = _interact(layout, state, who, events)
    # The grill cooks by itself, one tick per timestep.
    grills = list(state.grills)
    for i, cooked in enumerate(grills):
        if cooked is not None and cooked < layout.cook_time:
            grills[i] = cooked + 1
            if grills[i] == layout.cook_time:
                events.append(Event("steak_ready", None, tiles.MEAT, layout.positions(tiles.GRILL)[i]))
    # Built directly: dataclasses.replace is the engine's hottest call otherwise.
    after = WorldState(
        state.tick + 1,
        state.agents,
        tuple(grills),
        state.boards,
        state.sinks,
        state.counters,
        state.delivered,
        state.orders,
    )
    return after, tuple(events)


__all__ = ["HUMAN", "ROBOT", "Event", "event_from_dict", "event_to_dict", "step"]
