"""The human's knowledge base (KB): last acknowledged status of each tracked variable.

Tracked variables (as in the original study): each grill, each chopping board, each sink, and
what the robot holds. A variable's status is acknowledged only after its location has been in
the FOV for `kb_delay` consecutive ticks showing the same status; leaving the FOV keeps the
last acknowledged status. The human's own interactions update the KB at once. The KB starts
equal to the world (the kitchen is empty and known to be so when the trial begins).

KB gap = number of tracked variables whose KB status differs from the world's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos
from steakhouse.domain.rules import Event
from steakhouse.domain.state import HUMAN, ROBOT, WorldState
from steakhouse.perception.fov import FovTable

ROBOT_VAR = "robot_holding"
UPDATE_LIMIT = 20_000  # memoised KB updates per model (each holds one KB): bounded for a long-running worker


@dataclass(frozen=True)
class KbVariable:
    key: str  # e.g. "grill@7,0", "robot_holding"
    kind: str  # grill | board | sink | robot
    pos: Pos | None  # station position; None for the robot (it moves)
    index: int  # station index within its kind

    def __reduce__(self) -> tuple[type[KbVariable], tuple[str, str, Pos | None, int]]:
        # Pickled by its constructor (a frozen class compiled by mypyc, see steakhouse/_native.py).
        return (KbVariable, (self.key, self.kind, self.pos, self.index))


def variables(layout: Layout) -> tuple[KbVariable, ...]:
    out: list[KbVariable] = []
    for kind, ch in (("grill", tiles.GRILL), ("board", tiles.BOARD), ("sink", tiles.SINK)):
        for i, p in enumerate(layout.positions(ch)):
            out.append(KbVariable(f"{kind}@{p[0]},{p[1]}", kind, p, i))
    out.append(KbVariable(ROBOT_VAR, "robot", None, 0))
    return tuple(out)


def grill_status(cooked: int | None, cook_time: int) -> str:
    if cooked is None:
        return "empty"
    return "ready" if cooked >= cook_time else "cooking"


def board_status(chops: int | None, chop_time: int) -> str:
    if chops is None:
        return "empty"
    return "garnish" if chops >= chop_time else f"onion:{chops}"


def sink_status(rinses: int | None, wash_time: int) -> str:
    if rinses is None:
        return "empty"
    return "clean" if rinses >= wash_time else f"dirty:{rinses}"


def status_value(status: str, done: int) -> int | None:
    """A station's contents as WorldState holds them, from its status (the inverse of the three
    functions above; `done` is the station's cook/chop/wash time). "cooking" does not say how
    far: it reads as just started."""
    if status == "empty":
        return None
    if status in ("ready", "garnish", "clean"):
        return done
    if ":" in status:  # onion:k, dirty:k
        return int(status.split(":", 1)[1])
    return 0  # cooking


def world_status(layout: Layout, state: WorldState, var: KbVariable) -> str:
    if var.kind == "grill":
        return grill_status(state.grills[var.index], layout.cook_time)
    if var.kind == "board":
        return board_status(state.boards[var.index], layout.chop_time)
    if var.kind == "sink":
        return sink_status(state.sinks[var.index], layout.wash_time)
    return state.robot.holding or "nothing"


def world_dict(layout: Layout, state: WorldState) -> dict[str, str]:
    """The world's status of every KB variable, keyed like KnowledgeBase.to_dict (the truth the
    dashboard compares the human's KB with; the browser never derives it itself)."""
    return {v.key: world_status(layout, state, v) for v in variables(layout)}


@dataclass(frozen=True, slots=True)
class KnowledgeBase:
    values: tuple[str, ...]  # acknowledged status per variable
    seen: tuple[str | None, ...]  # status being watched (None: not in view last tick)
    streak: tuple[int, ...]  # consecutive ticks `seen` has been watched

    def __init__(self, values: tuple[str, ...], seen: tuple[str | None, ...], streak: tuple[int, ...]) -> None:
        # Written out as AgentState's (domain/state.py): compiled, it runs as C.
        _set = object.__setattr__  # frozen
        _set(self, "values", values)
        _set(self, "seen", seen)
        _set(self, "streak", streak)

    def __eq__(self, other: object) -> bool:  # as AgentState's (domain/state.py)
        if other.__class__ is not KnowledgeBase:
            return NotImplemented
        assert isinstance(other, KnowledgeBase)
        return self.values == other.values and self.seen == other.seen and self.streak == other.streak

    def __hash__(self) -> int:
        return hash((self.values, self.seen, self.streak))

    def __reduce__(self) -> tuple[type[KnowledgeBase], tuple[tuple[str, ...], tuple[str | None, ...], tuple[int, ...]]]:
        # Pickled by its constructor (a frozen class compiled by mypyc, see steakhouse/_native.py).
        return (KnowledgeBase, (self.values, self.seen, self.streak))

    def to_dict(self, vars_: tuple[KbVariable, ...]) -> dict[str, Any]:
        return {v.key: val for v, val in zip(vars_, self.values, strict=True)}

    def state_dict(self) -> dict[str, Any]:
        return {"values": list(self.values), "seen": list(self.seen), "streak": list(self.streak)}

    @classmethod
    def from_state_dict(cls, d: dict[str, Any]) -> KnowledgeBase:
        return cls(tuple(d["values"]), tuple(d["seen"]), tuple(d["streak"]))


class KnowledgeModel:
    """KB dynamics for one layout, FOV and delay (static parts precomputed)."""

    def __init__(self, layout: Layout, fov: FovTable, kb_delay: int = 3) -> None:
        if kb_delay < 1:
            raise ValueError(f"kb_delay must be >= 1, got {kb_delay}")
        self.layout, self.fov, self.delay = layout, fov, kb_delay
        self.vars = variables(layout)
        self.keys = tuple(v.key for v in self.vars)
        # The robot variable is last (variables() appends it); stations have fixed positions.
        self._station_index = {v.pos: i for i, v in enumerate(self.vars) if v.pos is not None}
        self._station_views: dict[tuple[Pos, Pos], tuple[bool, ...]] = {}
        self._update_memo: dict[tuple, KnowledgeBase] = {}
        self._view_tiles: dict[tuple[Pos, Pos], frozenset[Pos]] = {}  # per (human pos, facing): few
        # human_model.subtask_options' answers for this model (it lives as long as the model).
        self.options_memo: dict[tuple, tuple[str, ...]] = {}

    def __reduce__(self) -> tuple[type[KnowledgeModel], tuple[Layout, FovTable, int]]:
        # Pickled (and deep-copied) by its constructor, as PathTables (domain/paths.py): the
        # memos start empty.
        return (KnowledgeModel, (self.layout, self.fov, self.delay))

    def statuses(self, state: WorldState) -> tuple[str, ...]:
        # world_status of every variable, in vars order (grills, boards, sinks by index, then the
        # robot), written out: the planners' rollouts ask this at every step.
        lay = self.layout
        cook, chop, wash = lay.cook_time, lay.chop_time, lay.wash_time
        return (
            *[grill_status(g, cook) for g in state.grills],
            *[board_status(b, chop) for b in state.boards],
            *[sink_status(s, wash) for s in state.sinks],
            state.robot.holding or "nothing",
        )

    def initial(self, state: WorldState) -> KnowledgeBase:
        n = len(self.vars)
        return KnowledgeBase(self.statuses(state), (None,) * n, (0,) * n)

    def in_view(self, state: WorldState, var: KbVariable) -> bool:
        where = state.robot.pos if var.pos is None else var.pos
        return self.fov.visible(state.human.pos, state.human.facing, where)

    def update(self, kb: KnowledgeBase, state: WorldState, events: tuple[Event, ...] = ()) -> KnowledgeBase:
        """The KB after the human observes `state` (the world right after a step with `events`)."""
        world = self.statuses(state)
        human = state.human
        view_key = (human.pos, human.facing)
        seen_tiles = self._view_tiles.get(view_key)
        if seen_tiles is None:  # FovTable.tiles, kept here too: a compiled dict read, not a Python call
            seen_tiles = self._view_tiles[view_key] = self.fov.tiles(human.pos, human.facing)
        robot_seen = state.robot.pos in seen_tiles
        changed = -1  # the station the human's own interaction just changed (known at once)
        for e in events:
            if e.agent == HUMAN and e.pos is not None:
                i = self._station_index.get(e.pos)
                if i is not None:
                    changed = i
        # The result is a function of this key alone; rollouts that differ only in where the
        # robot is (out of view) ask the same update again and again.
        key = (kb, world, human.pos, human.facing, robot_seen, changed)
        memo = self._update_memo
        found = memo.get(key)
        if found is None:
            shown = self._stations_in_view(human.pos, human.facing)
            view = tuple([w if seen else None for w, seen in zip(world, (*shown, robot_seen), strict=True)])
            if len(memo) >= UPDATE_LIMIT:
                memo.clear()
            found = memo[key] = self.see(kb, view, None if changed < 0 else {changed: world[changed]})
        return found

    def _stations_in_view(self, pos: Pos, facing: Pos) -> tuple[bool, ...]:
        """Which station variables (all but the robot, in vars order) the human sees from here."""
        key = (pos, facing)
        found = self._station_views.get(key)
        if found is None:
            tiles_ = self.fov.tiles(pos, facing)
            found = tuple(v.pos in tiles_ for v in self.vars if v.pos is not None)
            self._station_views[key] = found
        return found

    def see(
        self, kb: KnowledgeBase, view: tuple[str | None, ...], known: Mapping[int, str] | None = None
    ) -> KnowledgeBase:
        """The KB after one tick of looking: the delay rule on what is in view.

        `view[i]` is variable i's status as the human sees it now, None when it is out of view;
        `known` maps variables the human's own action just changed to their status (known at
        once). `update` calls this with the world's statuses; a client that only has masked
        frames (bots/participant.py) calls it with what its frame shows.
        """
        values, seen, streak = list(kb.values), list(kb.seen), list(kb.streak)
        if known:
            for i, changed in known.items():
                values[i] = changed
        for i, status in enumerate(view):
            if status is None:
                seen[i], streak[i] = None, 0
                continue
            if seen[i] == status:
                streak[i] += 1
            else:
                seen[i], streak[i] = status, 1
            if streak[i] >= self.delay:
                values[i] = status
        return KnowledgeBase(tuple(values), tuple(seen), tuple(streak))

    def observe(
        self, kb: KnowledgeBase, state: WorldState, events: tuple[Event, ...] = (), *, perfect: bool = False
    ) -> KnowledgeBase:
        """The human's KB after a step: `update`, or the world itself for a fully perceiving human."""
        return self.perfect(state) if perfect else self.update(kb, state, events)

    def gap(self, kb: KnowledgeBase, state: WorldState) -> int:
        return kb_gap(kb, self.statuses(state))

    def value(self, kb: KnowledgeBase, kind: str, index: int = 0) -> str:
        for i, var in enumerate(self.vars):
            if var.kind == kind and var.index == index:
                return kb.values[i]
        raise KeyError(kind)

    def perfect(self, state: WorldState) -> KnowledgeBase:
        """A KB equal to the world (a fully perceiving human)."""
        n = len(self.vars)
        return KnowledgeBase(self.statuses(state), (None,) * n, (0,) * n)


def kb_gap(kb: KnowledgeBase, world: tuple[str, ...]) -> int:
    return sum(1 for k, w in zip(kb.values, world, strict=True) if k != w)


__all__ = ["HUMAN", "ROBOT", "ROBOT_VAR", "KbVariable", "KnowledgeBase", "KnowledgeModel", "kb_gap"]
