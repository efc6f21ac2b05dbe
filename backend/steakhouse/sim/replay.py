"""The one replayer: re-simulate stored tick rows through the tick core and check them.

A row (a live trial's events-table payload, a recorded episode's row, an events.csv row) holds
the tick's human and robot actions, the subtask the human pursued and whether it interrupted,
and what the tick produced: the digest of the state after the step, the human's KB and gap. The
engine is deterministic, so advancing the same actions from the layout's initial state must
reproduce every stored digest and KB bit for bit; and since the human's subtask step is a pure
function of (state, subtask, make_rng(seed, "human", tick)), the stored human action can be
re-derived too. Pure: no clock, no I/O.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from steakhouse.agents.context import Kitchen
from steakhouse.domain import subtasks
from steakhouse.domain.rules import Event
from steakhouse.domain.state import HUMAN, Action, WorldState, chain_digest, initial_state
from steakhouse.perception.knowledge import KnowledgeBase
from steakhouse.sim.cells import as_bool, as_float, as_int, as_json, as_text
from steakhouse.sim.lazy_rng import lazy_rng
from steakhouse.sim.tick import Tick, advance


@dataclass(frozen=True)
class Mismatch:
    tick: int
    what: str  # "tick" | "human_action" | "digest" | "kb" | "kb_gap"
    expected: Any
    found: Any


@dataclass
class ReplayResult:
    initial: WorldState
    initial_kb: KnowledgeBase
    ticks: list[Tick] = field(default_factory=list)  # ticks[i]: what row i's step produced
    mismatches: list[Mismatch] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.mismatches

    @property
    def states(self) -> list[WorldState]:
        """states[0] is the initial state; states[i + 1] follows row i."""
        return [self.initial, *(t.state for t in self.ticks)]

    @property
    def events(self) -> list[tuple[Event, ...]]:
        return [t.events for t in self.ticks]

    @property
    def final(self) -> WorldState:
        return self.ticks[-1].state if self.ticks else self.initial

    @property
    def kb(self) -> KnowledgeBase:
        """The human's KB after the last replayed row."""
        return self.ticks[-1].kb if self.ticks else self.initial_kb

    @property
    def digest(self) -> str:
        """The chained digest of the replayed ticks (an episode's `digest`)."""
        return chain_digest(t.digest for t in self.ticks)


def human_action_for(kitchen: Kitchen, state: WorldState, seed: int, subtask: str) -> Action:
    """The action the human's subtask produces at this state (what the trial applied)."""
    rng = lazy_rng(seed, "human", state.tick)  # make_rng's, built only if a draw is needed
    return subtasks.next_action(kitchen.layout, kitchen.paths, state, HUMAN, subtask, rng)


def _stored_differences(row: Mapping[str, Any], tick: Tick) -> list[Mismatch]:
    """What the row says the step produced, against what it did (fields the row carries)."""
    found: list[Mismatch] = []
    stored = as_text(row.get("digest"))
    if stored is not None and stored != tick.digest:
        found.append(Mismatch(tick.tick, "digest", tick.digest, stored))
    kb = as_json(row.get("kb"))
    if kb is not None and dict(kb) != dict(zip(tick.kb_keys, tick.kb.values, strict=True)):
        found.append(Mismatch(tick.tick, "kb", tick.to_row()["kb"], dict(kb)))
    gap = as_float(row.get("kb_gap"))
    if gap is not None and gap != tick.kb_gap:
        found.append(Mismatch(tick.tick, "kb_gap", tick.kb_gap, gap))
    return found


def replay(
    kitchen: Kitchen,
    seed: int,
    rows: Iterable[Mapping[str, Any]],
    *,
    perfect_kb: bool = False,
    check_human: bool = True,
    stop_at_first_mismatch: bool = True,
) -> ReplayResult:
    """Advance the stored actions from the initial state; compare what each row says it produced.

    Each row needs `tick`, `human_action`, `robot_action`; with `digest`, `kb`, `kb_gap` those
    are checked; with `human_subtask` the human action is re-derived and checked (`check_human`).
    `perfect_kb`: the rows come from a fully perceiving simulated human.
    """
    state = initial_state(kitchen.layout)
    kb = kitchen.knowledge.initial(state)  # the kitchen starts empty and known to be so
    result = ReplayResult(initial=state, initial_kb=kb)
    for row in sorted(rows, key=lambda r: int(as_float(r["tick"]) or 0)):
        number = as_int(row["tick"])
        if number != state.tick:
            result.mismatches.append(Mismatch(state.tick, "tick", state.tick, number))
            break
        human = Action.parse(str(row["human_action"]))
        robot = Action.parse(str(row["robot_action"]))
        subtask = as_text(row.get("human_subtask"))
        if check_human and subtask is not None:
            expected = human_action_for(kitchen, state, seed, subtask)
            if expected != human:
                result.mismatches.append(Mismatch(state.tick, "human_action", expected.label, human.label))
        tick = advance(
            kitchen,
            state,
            kb,
            (human, robot),
            human_subtask=subtask,
            interrupt=as_bool(row.get("interrupt")),
            perfect_kb=perfect_kb,
        )
        result.ticks.append(tick)
        result.mismatches.extend(_stored_differences(row, tick))
        state, kb = tick.state, tick.kb
        if result.mismatches and stop_at_first_mismatch:
            break
    return result


__all__ = ["Mismatch", "ReplayResult", "human_action_for", "replay"]
