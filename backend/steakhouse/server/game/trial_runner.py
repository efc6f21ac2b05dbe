"""One live trial as a state machine: participant input, subtask execution, robot move, step.

No I/O and no clock: the manager feeds it inputs, planner results and measured timings, and
stores the rows it returns. Per tick:

1. the human's action: a queued interrupt if there is one (it cancels the current subtask),
   else the next step of the chosen subtask's shortest path (seeded by make_rng(seed, "human",
   tick)), else stay. One input per tick and no backlog: a newer input replaces an unused one.
   The tick's `interrupt` is true when an interrupt move is applied, or when the participant
   picked a new subtask while the current one was unfinished (the shared measures' definition);
2. the robot's action: the planner's answer for this state, or, when it missed the deadline,
   the next step of its last subtask (when the planner named one) or stay;
3. one step of the tick core (sim/tick.py: engine step, KB update, KB gap, FOV, digest,
   the subtask's progress);
4. a row for the events table: the tick's row (`Tick.to_row()`) with the participant's inputs,
   robot diagnostics and timings added.

`snapshot()` is the resume point stored in trials.last_state; `restore()` rebuilds from it.
`from_rows()` rebuilds from the stored events alone (by replay) when no snapshot fits.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from steakhouse.agents.context import Kitchen
from steakhouse.domain import subtasks
from steakhouse.domain.rules import Event, event_from_dict, event_to_dict
from steakhouse.domain.state import ROBOT, Action, WorldState, initial_state, state_digest
from steakhouse.perception import task_offer
from steakhouse.perception.fov import FovTable, fov_table
from steakhouse.perception.knowledge import KnowledgeBase
from steakhouse.server.game import memory_codec
from steakhouse.server.game.frames import admin_frame, participant_frame
from steakhouse.server.game.messages import MessageError
from steakhouse.sim.lazy_rng import lazy_rng
from steakhouse.sim.replay import human_action_for, replay
from steakhouse.sim.tick import advance

SNAPSHOT_VERSION = 1
# Why a trial ended (stored in the last row and the metrics).
COMPLETED, HORIZON, TIME_LIMIT = "completed", "horizon", "time_limit"


@dataclass(frozen=True, slots=True)
class DecisionRequest:
    """What a planner worker needs for one decision (all picklable)."""

    tick: int
    state: WorldState
    memory: Any
    fresh_memory: bool  # True: the worker starts from policy.initial_memory(state)
    events: tuple[Event, ...]
    seed: int


@dataclass(frozen=True, slots=True)
class DecisionResult:
    tick: int
    action: Action
    memory: Any
    info: dict[str, Any]
    compute_ms: float


@dataclass(frozen=True, slots=True)
class HumanMove:
    action: Action
    interrupt: bool  # an interrupt move, or a new subtask picked while one was unfinished
    subtask: str | None  # the subtask that produced the action (None for interrupt moves / idle)
    picked: str | None  # a subtask the participant picked since the last tick


@dataclass(frozen=True, slots=True)
class RobotMove:
    action: Action
    deadline_miss: bool
    planner_ms: float | None  # submit -> answer, as the server saw it (None when missed)
    compute_ms: float | None  # inside the worker
    fallback: str | None  # "last_plan" | "stay" when the planner missed
    info: dict[str, Any] = field(default_factory=dict)
    error: str | None = None


class TrialRunner:
    def __init__(self, kitchen: Kitchen, *, seed: int, max_ticks: int) -> None:
        if max_ticks < 1:
            raise ValueError(f"max_ticks must be positive, got {max_ticks}")
        self.kitchen, self.seed, self.max_ticks = kitchen, seed, max_ticks
        self.layout = kitchen.layout
        self.fov: FovTable = fov_table(kitchen.layout, kitchen.fov)
        self.state: WorldState = initial_state(self.layout)
        self.kb: KnowledgeBase = kitchen.knowledge.initial(self.state)
        self.subtask: str | None = None
        self.last_human_action: Action | None = None  # shown in the next frame (the human's own)
        self.unfinished: str | None = None  # the subtask still going after the last step
        self._interrupt: Action | None = None
        self._picked: str | None = None
        self.robot_memory: Any = None
        self.memory_fresh = True
        self.robot_events: tuple[Event, ...] = ()
        self.robot_subtask: str | None = None
        self.robot_info: dict[str, Any] = {}
        self.end_reason: str | None = None
        self.memory_restored = True  # False after a resume that had to start a fresh memory
        # (tick, {"subtask", "message"}): the participant's chosen task failed on arrival then.
        self.feedback: tuple[int, dict[str, Any]] | None = None

    # -- participant input ---------------------------------------------------------------------
    def pick(self, name: str) -> None:
        """The participant picks a subtask; raises MessageError when it cannot start now."""
        if name not in subtasks.SPECS:
            raise MessageError("unknown_subtask", f"unknown subtask {name!r}")
        holding = self.state.human.holding
        offered = subtasks.available(holding)
        if name not in offered:
            raise MessageError(
                "subtask_unavailable",
                f"cannot start {name!r} holding {holding or 'nothing'}; available: {', '.join(offered)}",
            )
        self.subtask, self._picked, self._interrupt = name, name, None

    def interrupt(self, label: str) -> None:
        """A direct action for the next tick; it cancels the current subtask."""
        try:
            action = Action.parse(label)
        except ValueError as exc:
            raise MessageError("unknown_action", str(exc)) from None
        self._interrupt, self.subtask = action, None

    # -- one tick ------------------------------------------------------------------------------
    @property
    def over(self) -> bool:
        return self.end_reason is not None

    def decision_request(self) -> DecisionRequest:
        return DecisionRequest(
            tick=self.state.tick,
            state=self.state,
            memory=self.robot_memory,
            fresh_memory=self.memory_fresh,
            events=self.robot_events,
            seed=self.seed,
        )

    def human_move(self) -> HumanMove:
        """Consume this tick's input and say what the human does."""
        picked, self._picked = self._picked, None
        if self._interrupt is not None:
            action, self._interrupt = self._interrupt, None
            return HumanMove(action, True, None, picked)
        if self.subtask is not None:
            action = human_action_for(self.kitchen, self.state, self.seed, self.subtask)
            switched = picked is not None and self.unfinished not in (None, self.subtask)
            return HumanMove(action, switched, self.subtask, picked)
        return HumanMove(Action.STAY, False, None, picked)

    def robot_move(
        self, result: DecisionResult | None, *, planner_ms: float | None = None, error: str | None = None
    ) -> RobotMove:
        """The planner's answer for this tick, or the fallback when it is missing or stale.

        On a miss the memory stays what it was before the missed decision, so the planner's
        next decision continues from a consistent memory.
        """
        if result is not None and result.tick == self.state.tick:
            self.robot_memory, self.memory_fresh = result.memory, False
            self.robot_info = dict(result.info)
            named = result.info.get("subtask")
            self.robot_subtask = named if isinstance(named, str) and named in subtasks.SPECS else None
            return RobotMove(result.action, False, planner_ms, result.compute_ms, None, self.robot_info)
        if self.robot_subtask is not None:
            k = self.kitchen
            rng = lazy_rng(self.seed, "robot", self.state.tick)  # make_rng's, built only if drawn from
            action = subtasks.next_action(k.layout, k.paths, self.state, ROBOT, self.robot_subtask, rng)
            return RobotMove(action, True, None, None, "last_plan", {}, error)
        return RobotMove(Action.STAY, True, None, None, "stay", {}, error)

    def advance(
        self,
        human: HumanMove,
        robot: RobotMove,
        *,
        lateness_ms: float = 0.0,
        time_up: bool = False,
        extra: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """Apply one step; return the events-table payload for this tick."""
        if self.over:
            raise RuntimeError("the trial is over")
        k = self.kitchen
        tick = advance(
            k, self.state, self.kb, (human.action, robot.action), human_subtask=human.subtask, interrupt=human.interrupt
        )
        if tick.human_outcome == subtasks.Progress.FAILED.value and human.subtask is not None:
            message = task_offer.failure_message(k.knowledge, tick.state, human.subtask)
            self.feedback = (tick.state.tick, {"subtask": human.subtask, "message": message})
        if tick.human_outcome not in (None, subtasks.Progress.ACTIVE.value):
            self.subtask = None
        self.unfinished = self.subtask
        self.state, self.kb, self.robot_events = tick.state, tick.kb, tick.events
        self.last_human_action = human.action
        if tick.state.done:
            self.end_reason = COMPLETED
        elif tick.state.tick >= self.max_ticks:
            self.end_reason = HORIZON
        elif time_up:
            self.end_reason = TIME_LIMIT
        row = tick.to_row()
        row.update(
            {
                "subtask_picked": human.picked,
                "subtask_after": self.subtask,
                "planner_ms": None if robot.planner_ms is None else round(robot.planner_ms, 3),
                "planner_compute_ms": None if robot.compute_ms is None else round(robot.compute_ms, 3),
                "deadline_miss": robot.deadline_miss,
                "fallback": robot.fallback,
                "planner_error": robot.error,
                "robot_info": robot.info,
                "lateness_ms": round(lateness_ms, 3),
                "done": self.end_reason is not None,
                "end_reason": self.end_reason,
            }
        )
        if extra:
            row.update(extra)
        return row

    def end(self, reason: str) -> None:
        """End without a step (the time limit reached while waiting)."""
        self.end_reason = self.end_reason or reason

    # -- frames --------------------------------------------------------------------------------
    def frame(self, *, status: str, time_left_s: float | None = None) -> dict[str, Any]:
        feedback = self.feedback[1] if self.feedback is not None and self.feedback[0] == self.state.tick else None
        return participant_frame(
            self.layout,
            self.fov,
            self.state,
            human_subtask=self.subtask,
            status=status,
            human_action=None if self.last_human_action is None else self.last_human_action.label,
            ticks_left=max(0, self.max_ticks - self.state.tick),
            time_left_s=time_left_s,
            offered=task_offer.offered(self.kitchen.knowledge, self.kb, self.state.human.holding),
            feedback=feedback,
        )

    def admin_frame(self, *, trial_id: str, status: str, planner: str, extra: dict[str, Any]) -> dict[str, Any]:
        k = self.kitchen
        return admin_frame(
            self.layout,
            self.fov,
            self.state,
            trial_id=trial_id,
            status=status,
            planner=planner,
            human_subtask=self.subtask,
            robot_subtask=self.robot_subtask,
            extra={
                "kb": self.kb.to_dict(k.knowledge.vars),
                "kb_gap": k.knowledge.gap(self.kb, self.state),
                "robot_info": self.robot_info,
                "ticks_left": max(0, self.max_ticks - self.state.tick),
                **extra,
            },
        )

    # -- resume --------------------------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """The resume point for trials.last_state (JSON)."""
        try:
            memory, restorable = memory_codec.encode(self.robot_memory), True
        except memory_codec.MemoryCodecError:
            memory, restorable = None, False
        return {
            "v": SNAPSHOT_VERSION,
            "state": self.state.to_dict(),
            "digest": state_digest(self.state),
            "kb": self.kb.state_dict(),
            "subtask": self.subtask,
            "unfinished": self.unfinished,
            "robot_memory": memory,
            "memory_fresh": self.memory_fresh or not restorable,
            "robot_events": [event_to_dict(e) for e in self.robot_events],
            "robot_subtask": self.robot_subtask,
            "end_reason": self.end_reason,
        }

    def restore(self, snap: Mapping[str, Any]) -> None:
        if snap.get("v") != SNAPSHOT_VERSION:
            raise ValueError(f"unknown snapshot version {snap.get('v')!r}")
        self.state = WorldState.from_dict(snap["state"])
        self.kb = KnowledgeBase.from_state_dict(snap["kb"])
        self.subtask = snap.get("subtask")
        self.unfinished = snap.get("unfinished", self.subtask)
        self.memory_fresh = bool(snap.get("memory_fresh", True))
        self.robot_memory = None
        if not self.memory_fresh:
            try:
                self.robot_memory = memory_codec.decode(snap.get("robot_memory"))
            except memory_codec.MemoryCodecError:
                self.memory_fresh, self.memory_restored = True, False
        self.robot_events = tuple(event_from_dict(e) for e in snap.get("robot_events", []))
        self.robot_subtask = snap.get("robot_subtask")
        self.end_reason = snap.get("end_reason")

    @classmethod
    def from_rows(
        cls, kitchen: Kitchen, *, seed: int, max_ticks: int, rows: Sequence[Mapping[str, Any]]
    ) -> TrialRunner:
        """Rebuild from the stored events alone: states by replay, the KB by re-observing them.

        The planner memory cannot be rebuilt this way (its decisions depended on timing), so the
        robot starts from a fresh memory; `memory_restored` says so. Raises ValueError when the
        replay does not reproduce the stored states and KB.
        """
        runner = cls(kitchen, seed=seed, max_ticks=max_ticks)
        result = replay(kitchen, seed, rows)
        if not result.ok:
            first = result.mismatches[0]
            raise ValueError(f"stored events do not replay: tick {first.tick}, {first.what} differs")
        runner.state, runner.kb = result.final, result.kb
        if rows:
            last = max(rows, key=lambda r: int(r["tick"]))
            runner.subtask = runner.unfinished = last.get("subtask_after")
            runner.robot_events = result.events[-1]
            info = last.get("robot_info") or {}
            named = info.get("subtask") if isinstance(info, Mapping) else None
            runner.robot_subtask = named if isinstance(named, str) and named in subtasks.SPECS else None
            runner.end_reason = last.get("end_reason")
            runner.memory_restored = False
        return runner
