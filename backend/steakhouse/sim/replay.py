"""Re-simulate a stored trial from its per-tick inputs and check it against the stored states.

A live trial logs, per tick, the human action actually applied, the robot action actually
applied, whether the human action was an interrupt, the subtask that drove it, and a digest of
the state after the step. The engine is deterministic, so stepping the same actions from the
layout's initial state must reproduce every stored digest bit for bit; and since the human's
subtask step is a pure function of (state, subtask, make_rng(seed, "human", tick)), the stored
human action can be re-derived too. Pure: no clock, no I/O; rows are plain dicts (from the
events table or events.csv).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from steakhouse.domain import subtasks
from steakhouse.domain.layout import Layout
from steakhouse.domain.paths import PathTables, build_path_tables
from steakhouse.domain.rules import Event, step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import HUMAN, Action, WorldState, initial_state
from steakhouse.sim.episode import state_digest


def event_to_dict(event: Event) -> dict[str, Any]:
    return {
        "kind": event.kind,
        "agent": event.agent,
        "obj": event.obj,
        "pos": list(event.pos) if event.pos is not None else None,
    }


def event_from_dict(d: Mapping[str, Any]) -> Event:
    pos = d.get("pos")
    return Event(str(d["kind"]), d.get("agent"), d.get("obj"), (int(pos[0]), int(pos[1])) if pos else None)


def _truthy(value: Any) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "yes")
    return bool(value)


@dataclass(frozen=True)
class Mismatch:
    tick: int
    what: str  # "tick" | "human_action" | "digest"
    expected: Any
    found: Any


@dataclass
class ReplayResult:
    states: list[WorldState]  # states[0] is the initial state; states[i + 1] follows row i
    events: list[tuple[Event, ...]]  # events[i]: what the step of row i produced
    mismatches: list[Mismatch] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.mismatches

    @property
    def final(self) -> WorldState:
        return self.states[-1]


def human_action_for(
    layout: Layout, paths: PathTables, state: WorldState, seed: int, subtask: str
) -> Action:
    """The action the human's subtask produces at this state (what the live trial applied)."""
    return subtasks.next_action(layout, paths, state, HUMAN, subtask, make_rng(seed, "human", state.tick))


def replay(
    layout: Layout,
    seed: int,
    rows: Iterable[Mapping[str, Any]],
    *,
    paths: PathTables | None = None,
    check_human: bool = True,
    stop_at_first_mismatch: bool = True,
) -> ReplayResult:
    """Step the stored actions from the initial state; compare digests (and human actions).

    Each row needs `tick`, `human_action`, `robot_action`; with `digest` the resulting state is
    checked; with `subtask` (and `interrupt` false) the human action is re-derived and checked.
    """
    paths = paths or build_path_tables(layout)
    state = initial_state(layout)
    result = ReplayResult(states=[state], events=[])
    for row in sorted(rows, key=lambda r: int(r["tick"])):
        tick = int(row["tick"])
        if tick != state.tick:
            result.mismatches.append(Mismatch(state.tick, "tick", state.tick, tick))
            break
        human = Action.parse(str(row["human_action"]))
        robot = Action.parse(str(row["robot_action"]))
        subtask = row.get("subtask") or None
        if check_human and subtask and not _truthy(row.get("interrupt")):
            expected = human_action_for(layout, paths, state, seed, str(subtask))
            if expected != human:
                result.mismatches.append(Mismatch(tick, "human_action", expected.label, human.label))
        state, events = step(layout, state, (human, robot))
        result.states.append(state)
        result.events.append(events)
        stored = row.get("digest")
        if stored and stored != state_digest(state):
            result.mismatches.append(Mismatch(tick, "digest", state_digest(state), stored))
        if result.mismatches and stop_at_first_mismatch:
            break
    return result
