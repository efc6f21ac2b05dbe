"""World state: frozen, hashable, JSON-serialisable.

Station contents are tuples indexed like the layout's station positions (layout.positions(ch)),
so a state is a handful of small tuples and hashing it is cheap.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass, replace
from enum import IntEnum
from typing import Any

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos

HUMAN, ROBOT = 0, 1  # agent indices, everywhere


class Action(IntEnum):
    UP = 0
    DOWN = 1
    LEFT = 2
    RIGHT = 3
    STAY = 4
    INTERACT = 5

    @property
    def label(self) -> str:
        return self.name.lower()

    @classmethod
    def parse(cls, name: str) -> Action:
        try:
            return cls[name.upper()]
        except KeyError:
            raise ValueError(f"unknown action {name!r}; one of {', '.join(a.label for a in cls)}") from None


ACTIONS: tuple[Action, ...] = tuple(Action)
DIRECTIONS: dict[Action, Pos] = {
    Action.UP: (0, -1),
    Action.DOWN: (0, 1),
    Action.LEFT: (-1, 0),
    Action.RIGHT: (1, 0),
}
FACINGS: tuple[Pos, ...] = ((0, -1), (0, 1), (-1, 0), (1, 0))  # index = direction action value
FACING_INDEX: dict[Pos, int] = {f: i for i, f in enumerate(FACINGS)}
START_FACING: Pos = (0, -1)


@dataclass(frozen=True, slots=True)
class AgentState:
    pos: Pos
    facing: Pos
    holding: str | None = None

    # __init__, __eq__ and __hash__ written out (the dataclass's own, field by field), so that the
    # compiled class (steakhouse/_native.py) runs them as C instead of the dataclass module's
    # generated Python: the planners build, hash and compare states at every rollout step.
    def __init__(self, pos: Pos, facing: Pos, holding: str | None = None) -> None:
        _set = object.__setattr__  # frozen: the class's own __setattr__ refuses
        _set(self, "pos", pos)
        _set(self, "facing", facing)
        _set(self, "holding", holding)

    @property
    def faced(self) -> Pos:
        return (self.pos[0] + self.facing[0], self.pos[1] + self.facing[1])

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not AgentState:
            return NotImplemented
        assert isinstance(other, AgentState)
        return self.pos == other.pos and self.facing == other.facing and self.holding == other.holding

    def __hash__(self) -> int:
        return hash((self.pos, self.facing, self.holding))

    def __reduce__(self) -> tuple[type[AgentState], tuple[Pos, Pos, str | None]]:
        # Pickled by its constructor (the planner workers' pipes): a frozen class compiled by
        # mypyc (steakhouse/_native.py) cannot be restored attribute by attribute.
        return (AgentState, (self.pos, self.facing, self.holding))

    def to_dict(self) -> dict[str, Any]:
        return {"pos": list(self.pos), "facing": list(self.facing), "holding": self.holding}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AgentState:
        return cls(tuple(d["pos"]), tuple(d["facing"]), d.get("holding"))


@dataclass(frozen=True, slots=True)
class WorldState:
    """Everything that changes during an episode.

    grills[i]: None (empty) or ticks cooked so far (ready at layout.cook_time).
    boards[i]: None (empty) or chops so far (garnish at layout.chop_time).
    sinks[i]: None (empty) or rinses so far (clean plate at layout.wash_time).
    counters: sorted (pos, object) pairs for counters that carry something.
    """

    tick: int
    agents: tuple[AgentState, AgentState]  # (human, robot)
    grills: tuple[int | None, ...]
    boards: tuple[int | None, ...]
    sinks: tuple[int | None, ...]
    counters: tuple[tuple[Pos, str], ...] = ()
    delivered: int = 0
    orders: int = 4

    def __init__(
        self,
        tick: int,
        agents: tuple[AgentState, AgentState],
        grills: tuple[int | None, ...],
        boards: tuple[int | None, ...],
        sinks: tuple[int | None, ...],
        counters: tuple[tuple[Pos, str], ...] = (),
        delivered: int = 0,
        orders: int = 4,
    ) -> None:  # as AgentState's
        _set = object.__setattr__
        _set(self, "tick", tick)
        _set(self, "agents", agents)
        _set(self, "grills", grills)
        _set(self, "boards", boards)
        _set(self, "sinks", sinks)
        _set(self, "counters", counters)
        _set(self, "delivered", delivered)
        _set(self, "orders", orders)

    @property
    def human(self) -> AgentState:
        return self.agents[HUMAN]

    @property
    def robot(self) -> AgentState:
        return self.agents[ROBOT]

    @property
    def orders_left(self) -> int:
        return self.orders - self.delivered

    @property
    def done(self) -> bool:
        return self.delivered >= self.orders

    def counter_at(self, pos: Pos) -> str | None:
        for p, obj in self.counters:
            if p == pos:
                return obj
        return None

    def __eq__(self, other: object) -> bool:  # as AgentState's
        if other.__class__ is not WorldState:
            return NotImplemented
        assert isinstance(other, WorldState)
        return (
            self.tick == other.tick
            and self.agents == other.agents
            and self.grills == other.grills
            and self.boards == other.boards
            and self.sinks == other.sinks
            and self.counters == other.counters
            and self.delivered == other.delivered
            and self.orders == other.orders
        )

    def __hash__(self) -> int:
        return hash(
            (self.tick, self.agents, self.grills, self.boards, self.sinks, self.counters, self.delivered, self.orders)
        )

    def __reduce__(self) -> tuple[type[WorldState], tuple[Any, ...]]:
        # Pickled by its constructor, as AgentState.
        return (
            WorldState,
            (self.tick, self.agents, self.grills, self.boards, self.sinks, self.counters, self.delivered, self.orders),
        )

    def with_agent(self, index: int, agent: AgentState) -> WorldState:
        agents = (agent, self.agents[1]) if index == HUMAN else (self.agents[0], agent)
        return replace(self, agents=agents)

    def to_dict(self) -> dict[str, Any]:
        return {
            "tick": self.tick,
            "agents": [a.to_dict() for a in self.agents],
            "grills": list(self.grills),
            "boards": list(self.boards),
            "sinks": list(self.sinks),
            "counters": [[list(p), o] for p, o in self.counters],
            "delivered": self.delivered,
            "orders": self.orders,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> WorldState:
        return cls(
            tick=int(d["tick"]),
            agents=(AgentState.from_dict(d["agents"][0]), AgentState.from_dict(d["agents"][1])),
            grills=tuple(d["grills"]),
            boards=tuple(d["boards"]),
            sinks=tuple(d["sinks"]),
            counters=tuple((tuple(p), o) for p, o in d["counters"]),
            delivered=int(d["delivered"]),
            orders=int(d["orders"]),
        )


def initial_state(layout: Layout) -> WorldState:
    """The start of an episode: empty stations, empty hands, both agents facing up."""
    return WorldState(
        tick=0,
        agents=(AgentState(layout.human_start, START_FACING), AgentState(layout.robot_start, START_FACING)),
        grills=(None,) * len(layout.positions(tiles.GRILL)),
        boards=(None,) * len(layout.positions(tiles.BOARD)),
        sinks=(None,) * len(layout.positions(tiles.SINK)),
        orders=layout.orders,
    )


def state_digest(state: WorldState) -> str:
    """A stable hash of a state (Python's hash() is salted per process): the per-tick digest,
    SHA-256 of `json.dumps(state.to_dict(), sort_keys=True)`."""
    return hashlib.sha256(state_json(state).encode()).hexdigest()


def state_json(state: WorldState) -> str:
    """`json.dumps(state.to_dict(), sort_keys=True)`, character for character, written out: the
    digest is taken every tick (simulation and server alike), and the generic encoder (building
    the dict, sorting its keys) took ~5x longer than the state's fixed shape needs.
    tests/domain/test_state.py compares the two on every state of whole episodes."""
    human, robot = state.agents
    counters = ", ".join(f"[[{p[0]}, {p[1]}], {_json_text(o)}]" for p, o in state.counters)
    return (
        f'{{"agents": [{_agent_json(human)}, {_agent_json(robot)}], "boards": {_json_ints(state.boards)}, '
        f'"counters": [{counters}], "delivered": {state.delivered}, "grills": {_json_ints(state.grills)}, '
        f'"orders": {state.orders}, "sinks": {_json_ints(state.sinks)}, "tick": {state.tick}}}'
    )


def _agent_json(a: AgentState) -> str:
    return (
        f'{{"facing": [{a.facing[0]}, {a.facing[1]}], "holding": {_json_text(a.holding)}, '
        f'"pos": [{a.pos[0]}, {a.pos[1]}]}}'
    )


def _json_ints(values: tuple[int | None, ...]) -> str:
    return "[" + ", ".join("null" if v is None else str(int(v)) for v in values) + "]"


_TEXTS: dict[str, str] = {}  # item name -> its JSON (a handful of names, escaped as json does)


def _json_text(text: str | None) -> str:
    if text is None:
        return "null"
    found = _TEXTS.get(text)
    if found is None:
        found = _TEXTS[text] = json.dumps(text)
    return found


def chain_digest(digests: Iterable[str]) -> str:
    """One hash over a run's per-tick digests, in tick order: the digest of a whole episode."""
    hasher = hashlib.sha256()
    for digest in digests:
        hasher.update(digest.encode())
    return hasher.hexdigest()
