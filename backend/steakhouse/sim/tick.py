"""One tick of the game, the core that episodes, the server's trials, replay and the checks share.

`advance(kitchen, state, kb, joint_action)` applies one engine step and everything that follows
from it: the human's KB update (after the step, with its acknowledgement delay), the KB gap, the
human's FOV and whether the robot stands in it, the progress of the subtask the human pursues,
and the digest of the state after the step. It is pure: the same inputs give the same `Tick`.

A `Tick` is a frozen record with one serialisation, `to_row()` / `Tick.from_row()`: the row the
server stores in its events table (the server adds its own fields: timings, inputs, pauses) and
a recorded episode keeps; `from_row` also reads a row of events.csv (every cell a string).

What the caller knows and the engine cannot, it passes in: `human_subtask`, the subtask the human
pursues at this tick (None: none, e.g. a direct action), and `interrupt`, true when the human
abandons or changes a subtask before finishing it at this tick (see sim/measures.py).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from steakhouse.agents.context import Kitchen
from steakhouse.domain import subtasks
from steakhouse.domain.layout import Pos
from steakhouse.domain.rules import Event, event_from_dict, event_to_dict, step
from steakhouse.domain.state import HUMAN, Action, WorldState, state_digest
from steakhouse.perception.knowledge import KnowledgeBase
from steakhouse.sim.cells import as_bool, as_int, as_json, as_text


@dataclass(frozen=True, slots=True)
class Tick:
    """What one step did. `tick` is the tick the joint action was taken at; `state` and all that
    is measured on it (KB, gap, FOV, digest) are after the step."""

    tick: int
    human_action: Action
    robot_action: Action
    state: WorldState
    events: tuple[Event, ...]
    kb: KnowledgeBase
    kb_keys: tuple[str, ...]  # the KB's variables, in the order of kb.values
    kb_gap: int
    fov: tuple[Pos, ...]  # the human's FOV after the step, in reading order
    robot_in_view: bool
    digest: str  # state_digest(state)
    human_subtask: str | None = None
    human_outcome: str | None = None  # subtasks.Progress of human_subtask after the step
    interrupt: bool = False

    def to_row(self) -> dict[str, Any]:
        """The row of this tick (JSON values only)."""
        watched = {
            key: [seen, streak]
            for key, seen, streak in zip(self.kb_keys, self.kb.seen, self.kb.streak, strict=True)
            if seen is not None
        }
        return {
            "tick": self.tick,
            "human_action": self.human_action.label,
            "robot_action": self.robot_action.label,
            "human_subtask": self.human_subtask,
            "subtask_outcome": self.human_outcome,
            "interrupt": self.interrupt,
            "events": [event_to_dict(e) for e in self.events],
            "kb": dict(zip(self.kb_keys, self.kb.values, strict=True)),
            "kb_watch": watched,
            "kb_gap": self.kb_gap,
            "robot_in_fov": self.robot_in_view,
            "fov": [list(p) for p in self.fov],
            "delivered": self.state.delivered,
            "orders_left": self.state.orders_left,
            "state": self.state.to_dict(),
            "digest": self.digest,
        }

    @classmethod
    def from_row(cls, row: Mapping[str, Any], kb_keys: Sequence[str] | None = None) -> Tick:
        """A tick back from its row (a stored JSON object or an events.csv row).

        `kb_keys` orders the KB's variables (a kitchen's `knowledge.vars` keys); by default the
        row's own order. Rows stored before the KB's watch state was recorded (`kb_watch`) read
        back with no variable being watched. Raises ValueError/KeyError on a malformed row.
        """
        kb_values: Mapping[str, str] = as_json(row["kb"]) or {}
        watch: Mapping[str, Sequence[Any]] = as_json(row.get("kb_watch")) or {}
        keys = tuple(kb_keys) if kb_keys is not None else tuple(kb_values)
        unwatched: tuple[None, int] = (None, 0)
        kb = KnowledgeBase(
            tuple(str(kb_values[k]) for k in keys),
            tuple(watch.get(k, unwatched)[0] for k in keys),
            tuple(int(watch.get(k, unwatched)[1]) for k in keys),
        )
        tick = as_int(row["tick"])
        if tick is None:
            raise ValueError(f"row without a tick: {row!r}")
        return cls(
            tick=tick,
            human_action=Action.parse(str(row["human_action"])),
            robot_action=Action.parse(str(row["robot_action"])),
            state=WorldState.from_dict(as_json(row["state"])),
            events=tuple(event_from_dict(e) for e in as_json(row["events"]) or ()),
            kb=kb,
            kb_keys=keys,
            kb_gap=int(as_int(row["kb_gap"]) or 0),
            fov=tuple((int(p[0]), int(p[1])) for p in as_json(row["fov"]) or ()),
            robot_in_view=as_bool(row["robot_in_fov"]),
            digest=str(row["digest"]),
            human_subtask=as_text(row.get("human_subtask")),
            human_outcome=as_text(row.get("subtask_outcome")),
            interrupt=as_bool(row.get("interrupt")),
        )


def advance(
    kitchen: Kitchen,
    state: WorldState,
    kb: KnowledgeBase,
    joint_action: tuple[Action, Action],
    *,
    human_subtask: str | None = None,
    interrupt: bool = False,
    perfect_kb: bool = False,
) -> Tick:
    """One step from `state` with (human action, robot action), and what it did to the human's
    knowledge and view. `perfect_kb`: the human perceives everything (the baseline's model)."""
    layout, knowledge = kitchen.layout, kitchen.knowledge
    after, events = step(layout, state, joint_action)
    outcome = None
    if human_subtask is not None:
        outcome = subtasks.progress(layout, state, after, HUMAN, human_subtask, joint_action[HUMAN], events).value
    kb = knowledge.observe(kb, after, events, perfect=perfect_kb)
    human = after.human
    return Tick(
        tick=state.tick,
        human_action=joint_action[0],
        robot_action=joint_action[1],
        state=after,
        events=events,
        kb=kb,
        kb_keys=knowledge.keys,
        kb_gap=knowledge.gap(kb, after),
        fov=knowledge.fov.ordered(human.pos, human.facing),
        robot_in_view=knowledge.fov.visible(human.pos, human.facing, after.robot.pos),
        digest=state_digest(after),
        human_subtask=human_subtask,
        human_outcome=outcome,
        interrupt=interrupt,
    )


__all__ = ["Tick", "advance"]
