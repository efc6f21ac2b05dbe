"""One running trial in memory: its runner, socket, pending planner decision, unsaved rows, and
the per-tick step that ties them together (called by the manager's tick loop; no awaits).

Each tick: collect the planner's answer for this state (or take the fallback: a deadline miss),
the human's move from the participant's input, one engine step, a row for the events table,
the next decision request (due just before the next tick), the masked frame out.
"""

from __future__ import annotations

import asyncio
import logging
import time
from dataclasses import dataclass, field
from typing import Any

from steakhouse import json_text
from steakhouse.server.game.connection import Connection
from steakhouse.server.game.planner_pool import PlannerPool, PolicySpec
from steakhouse.server.game.sim_clock import NO_DEADLINE, ReplyGate
from steakhouse.server.game.storage import Write
from steakhouse.server.game.trial_runner import DecisionResult, TrialRunner
from steakhouse.server.game.trial_time import PauseLog, RunClock, now_iso
from steakhouse.server.services.trial_params import TrialRuntime
from steakhouse.store.leases import Lease
from steakhouse.store.trials import FINISHED

log = logging.getLogger(__name__)


@dataclass
class PendingDecision:
    future: asyncio.Future[DecisionResult | None]
    tick: int
    submitted: float
    answered: float | None = None


@dataclass
class LiveTrial:
    runtime: TrialRuntime
    runner: TrialRunner
    spec: PolicySpec
    status: str
    lease: Lease  # this instance's hold on the trial; every write of its rows is fenced by it
    clock: RunClock = field(default_factory=RunClock)
    pauses: PauseLog = field(default_factory=PauseLog)
    conn: Connection | None = None
    conn_seq: int = 0  # the newest socket that took this trial (transport's sequence number)
    task: asyncio.Task[None] | None = None
    grace: asyncio.Task[None] | None = None
    pending: PendingDecision | None = None
    rows: list[dict[str, Any]] = field(default_factory=list)  # unsaved: {"tick", "payload": encoded}
    next_at: float = 0.0  # when the next tick is due (time.monotonic())
    generation: int = 0  # bumped per tick-loop start, so a stale loop stops
    deadline_misses: int = 0
    # The last tick's robot decision, for the admin live view's latency panel.
    last_decision: dict[str, Any] = field(default_factory=dict)
    # The ready step: a trial never started waits for the participant's Start (or the study's
    # time-out) before its clock runs; `ready_info` (how long, started by whom) goes on row 1.
    awaiting_ready: bool = False
    ready_since: float = 0.0
    ready_timer: asyncio.Task[None] | None = None
    ready_info: dict[str, Any] | None = None
    # On a pilot's simulated clock (sim_clock.py): decisions have no deadline, and the tick loop
    # waits for the participant's acknowledgement of each frame (`replies`).
    simulated: bool = False
    replies: ReplyGate = field(default_factory=ReplyGate)

    @property
    def trial_id(self) -> str:
        return self.runtime.trial_id

    @property
    def over(self) -> bool:
        """The one answer to "is this trial over": ended by the game (its runner's end reason,
        set by the tick that ended it) or by the lifecycle (done, abandoned)."""
        return self.runner.over or self.status in FINISHED

    @property
    def period(self) -> float:
        return 1.0 / self.runtime.tick_hz

    @property
    def margin(self) -> float:
        # Time kept between the planner's deadline and the tick, for the answer's trip back.
        return max(0.003, min(0.02, self.period * 0.1))

    def decision_deadline(self, tick_at: float) -> float:
        """When the decision for a tick due at `tick_at` must be in (never, on the simulated clock)."""
        return NO_DEADLINE if self.simulated else tick_at - self.margin

    # -- pauses --------------------------------------------------------------------------------
    def begin_pause(self, reason: str) -> None:
        self.clock.stop(time.monotonic())
        self.pauses.begin(reason, self.runner.state.tick)

    def end_pause(self, now: float) -> None:
        self.pauses.end()
        self.clock.start(now)

    # -- one tick ------------------------------------------------------------------------------
    def tick(self, pool: PlannerPool, now: float, lateness_ms: float) -> None:
        runner = self.runner
        elapsed = self.clock.read(now)
        limit = self.runtime.time_limit_s
        time_up = limit is not None and elapsed >= limit
        result, planner_ms, error = self.collect_decision()
        robot = runner.robot_move(result, planner_ms=planner_ms, error=error)
        human = runner.human_move()
        extra: dict[str, Any] = {"elapsed_s": round(elapsed, 3)}
        if self.ready_info is not None:
            extra["ready"], self.ready_info = self.ready_info, None
        ended_pauses = self.pauses.take_unrecorded()
        if ended_pauses:
            extra["pauses"] = ended_pauses
        if robot.deadline_miss:
            self.deadline_misses += 1
        pool.fallbacks.record(robot.deadline_miss)
        row = runner.advance(human, robot, lateness_ms=lateness_ms, time_up=time_up, extra=extra)
        # Encoded now (str() for what JSON lacks: a planner's info may carry anything); the row
        # waits for the flush as one bytes object (json_text.fragment).
        self.rows.append({"tick": row["tick"], "payload": json_text.fragment(row, default=str)})
        self.last_decision = {k: row[k] for k in ("planner_ms", "planner_compute_ms", "deadline_miss", "fallback")}
        if not runner.over:
            self.request_decision(pool, deadline=self.decision_deadline(self.next_at + self.period))
        if self.conn is not None:
            self.conn.send(self.frame())

    def request_decision(self, pool: PlannerPool, *, deadline: float) -> None:
        """Ask the planner about the current state; the answer is due by `deadline`."""
        if self.pending is not None:
            self.pending.future.cancel()
        request = self.runner.decision_request()
        future = pool.submit(self.spec, request, self.spec.budget_seconds(), deadline)
        pending = PendingDecision(future=future, tick=request.tick, submitted=time.monotonic())

        def answered(_: asyncio.Future[DecisionResult | None], p: PendingDecision = pending) -> None:
            p.answered = time.monotonic()

        future.add_done_callback(answered)
        self.pending = pending

    def collect_decision(self) -> tuple[DecisionResult | None, float | None, str | None]:
        """(answer or None for a miss, submit-to-answer ms, error text)."""
        pending, self.pending = self.pending, None
        if pending is None:
            return None, None, "no decision requested"
        future = pending.future
        if not future.done():
            future.cancel()  # not sent yet: dropped; being computed: its answer is ignored
            return None, None, None
        if future.cancelled():
            return None, None, "cancelled"
        exc = future.exception()
        if exc is not None:
            log.warning("trial %s: planner failed: %s", self.trial_id, exc)
            return None, None, f"{type(exc).__name__}: {exc}"[:500]
        result = future.result()
        if result is None or result.tick != self.runner.state.tick:
            return None, None, None
        answered = pending.answered if pending.answered is not None else pending.submitted
        return result, (answered - pending.submitted) * 1000.0, None

    def drop_decision(self) -> None:
        if self.pending is not None:
            self.pending.future.cancel()
            self.pending = None

    def ready_message(self) -> dict[str, Any]:
        """`round_ready`: the round waits for the participant's `ready` (or the time-out)."""
        left = self.runtime.ready_timeout_s - (time.monotonic() - self.ready_since)
        return {"type": "round_ready", "timeout_s": round(max(0.0, left), 1)}

    # -- views and persistence -----------------------------------------------------------------
    def frame(self) -> dict[str, Any]:
        limit = self.runtime.time_limit_s
        time_left = None if limit is None else max(0.0, limit - self.clock.elapsed_s)
        return self.runner.frame(status="done" if self.over else "running", time_left_s=time_left)

    def admin_frame(self, *, lateness_ms: float | None, fallback_rate: float | None = None) -> dict[str, Any]:
        """`fallback_rate`: the instance's recent planner fallback rate (every live trial's)."""
        return self.runner.admin_frame(
            trial_id=self.trial_id,
            status=self.status,
            planner=self.runtime.planner,
            extra={
                "lateness_ms": None if lateness_ms is None else round(lateness_ms, 3),
                "deadline_misses": self.deadline_misses,
                "connected": self.conn is not None,
                "tick_hz": self.runtime.tick_hz,
                "instance_fallback_rate": fallback_rate,
                **self.last_decision,
            },
        )

    def take_write(self, status: str | None = None) -> Write:
        """The unsaved rows (removed from memory) and the resume point after them."""
        rows, self.rows = self.rows, []
        snap = self.runner.snapshot()
        snap["saved_at"] = now_iso()
        snap["elapsed_s"] = self.clock.elapsed_s
        snap["pauses"] = list(self.pauses.ended)
        if self.pauses.current is not None:
            snap["paused"] = dict(self.pauses.current)
        return Write(self.trial_id, rows, snap, self.runner.state.tick, self.lease, status)

    def put_back(self, write: Write) -> None:
        """A write that failed: its rows go back in front of any newer ones."""
        self.rows = write.rows + self.rows
