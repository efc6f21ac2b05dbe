"""The live trials of one server process: tick loops, sockets, pause/resume, durable logs.

One asyncio task per running trial ticks at the trial's rate. The planner runs in the worker
pool: a decision for the state after a tick is submitted right after that tick and collected at
the next one, so it has nearly a whole period; an answer that is not there by then is a deadline
miss (fallback move). The tick loop never awaits the database or a client: rows collect in
memory and a flusher writes every trial's new rows and resume point in one transaction at least
twice a second (asyncio.to_thread), so a crash loses at most about half a second of ticks.

Disconnect: the trial pauses (the world does not advance) for the study's grace window;
reconnecting with the same token resumes at the same tick, the pause is recorded on the next
row and in the resume point. Past the window the trial is abandoned, its data kept. After a
crash, trials left 'running' become 'paused' at startup and resume from their stored state
(checked by replaying the stored events) when the participant reconnects.
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import json
import logging
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from sqlalchemy.exc import IntegrityError
from starlette.websockets import WebSocket

from steakhouse.server.game.connection import (
    CLOSE_CONFLICT,
    CLOSE_FORBIDDEN,
    CLOSE_NOT_FOUND,
    CLOSE_REPLACED,
    CLOSE_UNAUTHORIZED,
    Connection,
)
from steakhouse.server.game.messages import (
    InterruptMessage,
    MessageError,
    PingMessage,
    SubtaskMessage,
    error_message,
    parse_client_message,
)
from steakhouse.server.game.metrics import participant_summary, trial_metrics
from steakhouse.server.game.planner_pool import PlannerPool, PolicySpec, build_kitchen
from steakhouse.server.game.trial_runner import DecisionResult, TrialRunner
from steakhouse.server.services import flow
from steakhouse.server.services.auth import authorize_trial, token_matches
from steakhouse.server.services.catalog import config_of
from steakhouse.server.services.trial_params import TrialRuntime, trial_runtime
from steakhouse.server.state import AppState
from steakhouse.sim.episode import state_digest
from steakhouse.sim.replay import replay
from steakhouse.store import studies as study_store
from steakhouse.store import trials as trial_store
from steakhouse.store.models import Participant
from steakhouse.store.types import utcnow
from steakhouse.study.planners import resolve_planner

log = logging.getLogger(__name__)

RUNNING, PAUSED, DONE, ABANDONED, INTERRUPTED = (
    trial_store.RUNNING,
    trial_store.PAUSED,
    trial_store.DONE,
    trial_store.ABANDONED,
    trial_store.INTERRUPTED,
)
FLUSH_INTERVAL_S = 0.5
MAX_EVENTS = 200_000  # above the largest horizon a study config allows
FINISH_ATTEMPTS = 5


class TrialUnavailable(Exception):
    def __init__(self, code: str, message: str, close_code: int) -> None:
        super().__init__(message)
        self.code, self.message, self.close_code = code, message, close_code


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
    conn: Connection | None = None
    task: asyncio.Task[None] | None = None
    grace: asyncio.Task[None] | None = None
    pending: PendingDecision | None = None
    rows: list[dict[str, Any]] = field(default_factory=list)
    pause: dict[str, Any] | None = None  # the pause in progress: reason, started_at, tick
    pause_records: list[dict[str, Any]] = field(default_factory=list)  # ended pauses, for the next row
    # Times are time.monotonic(): uvloop's loop.time() has only millisecond resolution, and the
    # planner workers' deadlines are on this clock too.
    last_run_at: float = 0.0  # when the running clock was last advanced
    next_at: float = 0.0  # when the next tick is due
    generation: int = 0  # bumped per tick-loop start, so a stale loop stops
    deadline_misses: int = 0
    # The last tick's robot decision, for the admin live view's latency panel.
    last_decision: dict[str, Any] = field(default_factory=dict)

    @property
    def trial_id(self) -> str:
        return self.runtime.trial_id

    @property
    def period(self) -> float:
        return 1.0 / self.runtime.tick_hz

    @property
    def margin(self) -> float:
        # Time kept between the planner's deadline and the tick, for the answer's trip back.
        return max(0.003, min(0.02, self.period * 0.1))


def _now_iso() -> str:
    return utcnow().isoformat()


def _jsonable(value: Any) -> Any:
    try:
        json.dumps(value)
        return value
    except (TypeError, ValueError):
        return json.loads(json.dumps(value, default=str))


def tune_for_latency() -> None:
    """Process settings for a steady tick: measured, without them a 10-trial server at 5 Hz
    had ticks 100-230 ms late. A full garbage collection walked every object the imports made
    (gc.freeze moves them out of the collector's way); and a database write in a worker thread
    held the GIL for the default 5 ms switch interval each time the tick loop wanted it back."""
    gc.freeze()
    sys.setswitchinterval(0.001)


class TrialManager:
    def __init__(
        self,
        app_state: AppState,
        *,
        pool: PlannerPool | None = None,
        flush_interval: float = FLUSH_INTERVAL_S,
    ) -> None:
        self.app_state = app_state
        self.db = app_state.db
        self.settings = app_state.settings
        self.pool = pool or PlannerPool()
        self.flush_interval = flush_interval
        self.live: dict[str, LiveTrial] = {}
        self.spectators: dict[str, set[Connection]] = {}
        self._attach_locks: dict[str, asyncio.Lock] = {}
        self._write_lock = asyncio.Lock()
        self._dormant: dict[str, asyncio.Task[None]] = {}  # grace timers of trials not in memory
        self._flusher: asyncio.Task[None] | None = None
        self._warming: asyncio.Task[None] | None = None
        self._stopping = False

    # -- lifecycle -----------------------------------------------------------------------------
    async def start(self) -> None:
        await self._recover()
        tune_for_latency()
        self._warming = asyncio.create_task(self._warm_up(), name="planner-warm-up")
        self._flusher = asyncio.create_task(self._flush_forever(), name="trial-flusher")

    async def _warm_up(self) -> None:
        """Build every known study's kitchens and policies (here and in each planner worker),
        so the first trials do not pay for it mid-game. In the background: the server answers
        at once, and a trial that starts before this is done waits for it."""
        specs = await asyncio.to_thread(self._known_specs)
        await asyncio.to_thread(lambda: [build_kitchen(spec) for spec in specs])
        self.pool.warm = specs
        self.pool.start()
        await self.pool.ready()
        for spec, problem in self.pool.problems().items():
            log.error("planner %r on %s cannot start; its trials will be refused: %s", spec.planner, spec.layout, problem)

    async def _pool_ready(self) -> None:
        if self._warming is not None:
            try:
                await asyncio.shield(self._warming)
            except Exception:
                log.exception("planner warm-up failed; trials build their planners on demand")
            self._warming = None

    async def stop(self) -> None:
        """Graceful shutdown: running trials pause (resumable after restart), rows are written."""
        self._stopping = True
        for live in list(self.live.values()):
            if live.status == RUNNING:
                self._pause(live, "server_stop")
            if live.grace is not None:
                live.grace.cancel()
            if live.pending is not None:
                live.pending.future.cancel()
            if live.conn is not None:
                live.conn.send(error_message("server_restart", "the server is restarting; reconnect to resume"))
                live.conn.close(1012, "server restart")
        for task in self._dormant.values():
            task.cancel()
        if self._warming is not None:
            self._warming.cancel()
        if self._flusher is not None:
            async with self._write_lock:  # never cancel it in the middle of a write
                self._flusher.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._flusher
        for live in list(self.live.values()):
            with contextlib.suppress(Exception):
                await self._persist(live, status=PAUSED if live.status == PAUSED else None)
        for conns in self.spectators.values():
            for conn in conns:
                conn.close(1012, "server restart")
        await self.pool.shutdown()

    def _known_specs(self) -> tuple[PolicySpec, ...]:
        specs: set[PolicySpec] = set()
        available = self.app_state.planner_names
        with self.db.session() as session:
            for study in study_store.list_studies(session):
                version = study_store.current_version(session, study_id=study.id)
                if version is None:
                    continue
                config = config_of(version)
                cells = [(c.planner, c.layout) for c in config.conditions]
                if config.practice is not None:
                    cells.append((config.practice.planner, config.practice.layout))
                for planner, layout in cells:
                    try:
                        resolution = resolve_planner(planner, available)
                    except ValueError:
                        continue
                    params = {} if resolution.substituted else config.planner_params(planner)
                    specs.add(
                        PolicySpec.of(
                            layout=layout,
                            layouts_dir=self.settings.layouts_dir,
                            fov_degrees=config.fov_degrees,
                            kb_delay=config.kb_delay,
                            planner=resolution.effective,
                            params=params,
                        )
                    )
        return tuple(sorted(specs, key=lambda s: (s.layout, s.planner, s.params_json)))

    async def _recover(self) -> None:
        """Trials a crash left 'running' become 'paused'; every paused trial gets its grace window."""
        rows = await asyncio.to_thread(self._recover_sync)
        for trial_id, grace_s in rows:
            self._dormant[trial_id] = asyncio.create_task(self._dormant_grace(trial_id, grace_s))
        if rows:
            log.info("recovered %d unfinished trials, paused awaiting reconnect", len(rows))

    def _recover_sync(self) -> list[tuple[str, float]]:
        found: list[tuple[str, float]] = []
        with self.db.session() as session:
            for trial in trial_store.trials_with_status(session, statuses=(RUNNING, PAUSED)):
                if trial.status == RUNNING:
                    trial_store.update_trial_progress(session, trial_id=trial.id, status=PAUSED)
                runtime = trial_runtime(session, trial_id=trial.id)
                found.append((trial.id, runtime.disconnect_grace_s if runtime else 0.0))
            session.commit()
        return found

    async def _dormant_grace(self, trial_id: str, grace_s: float) -> None:
        await asyncio.sleep(grace_s)
        self._dormant.pop(trial_id, None)
        if trial_id in self.live:
            return
        async with self._write_lock:
            await asyncio.to_thread(self._abandon_stored, trial_id)

    def _abandon_stored(self, trial_id: str) -> None:
        with self.db.session() as session:
            trial = trial_store.get_trial(session, trial_id=trial_id)
            if trial is None or trial.status not in (RUNNING, PAUSED):
                return
            rows = [e.payload for e in trial_store.list_events(session, trial_id=trial_id, limit=MAX_EVENTS)]
            metrics = trial_metrics(rows)
            metrics["pause_log"] = list((trial.last_state or {}).get("pauses", []))
            trial_store.finish_trial(session, trial_id=trial_id, status=ABANDONED, metrics=metrics)
            session.commit()
        log.info("trial %s abandoned: no reconnect within the grace window after restart", trial_id)

    # -- participant socket --------------------------------------------------------------------
    async def serve_participant(self, websocket: WebSocket, trial_id: str, token: str | None) -> None:
        await websocket.accept()
        conn = Connection(websocket)
        conn.start()
        live: LiveTrial | None = None
        try:
            try:
                runtime = await asyncio.to_thread(self._authorize, trial_id, token)
                if runtime.status in trial_store.FINISHED:
                    conn.send(await asyncio.to_thread(self._stored_trial_end, trial_id))
                else:
                    live = await self._attach(runtime, conn)
            except TrialUnavailable as exc:
                conn.send(error_message(exc.code, exc.message))
                conn.close(exc.close_code, exc.code)
                await conn.wait_closed()
                return
            await self._read_loop(websocket, conn, live)
        finally:
            if live is not None and live.conn is conn:
                await self._detach(live)
            conn.close()
            await conn.wait_closed(timeout=1.0)
            conn.cancel()

    def _authorize(self, trial_id: str, token: str | None) -> TrialRuntime:
        if not token:
            raise TrialUnavailable("unauthorized", "missing ?token=", CLOSE_UNAUTHORIZED)
        with self.db.session() as session:
            trial = authorize_trial(session, trial_id=trial_id, token=token)
            if trial is None:  # unknown trial or another participant's: the same answer
                raise TrialUnavailable("forbidden", "this token does not own that trial", CLOSE_FORBIDDEN)
            if trial.status not in trial_store.FINISHED:
                participant: Participant = trial.participant
                if participant.consented_at is None:
                    raise TrialUnavailable("consent_required", "consent first", CLOSE_CONFLICT)
                progress = flow.progress(session, participant=participant)
                if progress.step != "trial" or progress.trial_id != trial_id:
                    raise TrialUnavailable(
                        "not_current_trial",
                        f"this is not the participant's current step (next: {progress.step})",
                        CLOSE_CONFLICT,
                    )
            runtime = trial_runtime(session, trial_id=trial_id, tick_hz_override=self.settings.tick_hz)
            if runtime is None:
                raise TrialUnavailable("not_found", "no such trial", CLOSE_NOT_FOUND)
            return runtime

    def _stored_trial_end(self, trial_id: str) -> dict[str, Any]:
        with self.db.session() as session:
            trial = trial_store.get_trial(session, trial_id=trial_id)
            assert trial is not None
            last = trial.last_state or {}
            orders = int((last.get("state") or {}).get("orders", 0))
            summary = participant_summary(trial.metrics or {}, orders=orders)
            progress = flow.progress(session, participant=trial.participant)
            return self._trial_end_message(trial_id, trial.status, trial.last_tick or 0, summary, progress)

    @staticmethod
    def _trial_end_message(
        trial_id: str, status: str, tick: int, summary: dict[str, Any], progress: flow.Progress
    ) -> dict[str, Any]:
        return {
            "type": "trial_end",
            "trial_id": trial_id,
            "status": status,
            "tick": tick,
            "summary": summary,
            "next": {"step": progress.step, "trial_id": progress.trial_id},
        }

    async def _read_loop(self, websocket: WebSocket, conn: Connection, live: LiveTrial | None) -> None:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            if live is not None and live.conn is not conn:
                conn.send(error_message("replaced", "a newer connection took over this trial"))
                continue
            if not conn.limiter.allow():
                conn.send(error_message("rate_limited", "too many messages; slow down"))
                continue
            text = message.get("text")
            try:
                parsed = parse_client_message(text if text is not None else message.get("bytes"))
                if live is None or live.status in (DONE, ABANDONED) or live.runner.over:
                    raise MessageError("trial_finished", "this trial is over")
                if isinstance(parsed, SubtaskMessage):
                    live.runner.pick(parsed.name)
                elif isinstance(parsed, InterruptMessage):
                    live.runner.interrupt(parsed.action)
                else:
                    assert isinstance(parsed, PingMessage)  # a keep-alive: nothing to do
            except MessageError as exc:
                conn.send(error_message(exc.code, exc.message))

    # -- attach / detach -----------------------------------------------------------------------
    async def _attach(self, runtime: TrialRuntime, conn: Connection) -> LiveTrial:
        lock = self._attach_locks.setdefault(runtime.trial_id, asyncio.Lock())
        async with lock:
            live = self.live.get(runtime.trial_id)
            if live is None:
                live = await self._load(runtime)
                self.live[runtime.trial_id] = live
            if live.status in (DONE, ABANDONED):
                raise TrialUnavailable("trial_finished", "this trial is over", CLOSE_CONFLICT)
            old, live.conn = live.conn, conn
            if old is not None:
                old.send(error_message("replaced", "a newer connection took over this trial"))
                old.close(CLOSE_REPLACED, "replaced by a newer connection")
            dormant = self._dormant.pop(runtime.trial_id, None)
            if dormant is not None:
                dormant.cancel()
            if live.grace is not None:
                live.grace.cancel()
                live.grace = None
            conn.send(self._frame(live))
            if live.status != RUNNING:
                await self._resume(live)
            return live

    async def _load(self, runtime: TrialRuntime) -> LiveTrial:
        spec = PolicySpec.of(
            layout=runtime.layout,
            layouts_dir=self.settings.layouts_dir,
            fov_degrees=runtime.fov_degrees,
            kb_delay=runtime.kb_delay,
            planner=runtime.planner_effective,
            params=runtime.planner_params,
        )
        kitchen = await asyncio.to_thread(build_kitchen, spec)
        await self._pool_ready()
        try:
            await self.pool.prepare(spec)
        except Exception as exc:
            log.error("trial %s: planner %r cannot start: %s", runtime.trial_id, spec.planner, exc)
            raise TrialUnavailable(
                "planner_unavailable", "the robot for this trial cannot start; please tell the researchers",
                CLOSE_CONFLICT,
            ) from None
        max_ticks = runtime.horizon or kitchen.layout.horizon
        runner = TrialRunner(kitchen, seed=runtime.seed, max_ticks=max_ticks)
        pause: dict[str, Any] | None = None
        if runtime.status != trial_store.PENDING:
            try:
                runner, pause = await asyncio.to_thread(self._rebuild, runtime, runner)
            except ValueError as exc:
                log.error("trial %s cannot be resumed: %s", runtime.trial_id, exc)
                await asyncio.to_thread(self._mark_interrupted, runtime.trial_id)
                raise TrialUnavailable(
                    "trial_interrupted", "this trial cannot be resumed; its data is kept", CLOSE_CONFLICT
                ) from None
        live = LiveTrial(runtime=runtime, runner=runner, spec=spec, status=PAUSED, pause=pause)
        return live

    def _rebuild(self, runtime: TrialRuntime, fresh: TrialRunner) -> tuple[TrialRunner, dict[str, Any]]:
        """The runner at the last stored tick: from the snapshot, checked by replaying the stored
        events; from the events alone when the snapshot does not match. ValueError if neither."""
        with self.db.session() as session:
            rows = [e.payload for e in trial_store.list_events(session, trial_id=runtime.trial_id, limit=MAX_EVENTS)]
        snap = runtime.last_state
        runner = fresh
        if snap:
            runner.restore(snap)
            result = replay(runner.layout, runtime.seed, rows, paths=runner.kitchen.paths)
            if result.ok and state_digest(result.final) == snap.get("digest") == state_digest(runner.state):
                pause = dict(snap.get("paused") or {"reason": "server_restart", "started_at": snap.get("saved_at")})
                pause["tick"] = runner.state.tick
                return runner, pause
            log.warning("trial %s: stored resume point does not match its events; rebuilding", runtime.trial_id)
        rebuilt = TrialRunner.from_rows(fresh.kitchen, seed=runtime.seed, max_ticks=fresh.max_ticks, rows=rows)
        return rebuilt, {"reason": "server_restart", "started_at": None, "tick": rebuilt.state.tick}

    def _mark_interrupted(self, trial_id: str) -> None:
        with self.db.session() as session:
            trial_store.update_trial_progress(session, trial_id=trial_id, status=INTERRUPTED)
            session.commit()

    async def _resume(self, live: LiveTrial) -> None:
        if live.pause is not None:
            ended = _now_iso()
            record = {**live.pause, "ended_at": ended}
            started = live.pause.get("started_at")
            record["seconds"] = (
                round((datetime.fromisoformat(ended) - datetime.fromisoformat(started)).total_seconds(), 3)
                if started
                else None
            )
            live.runner.pauses.append(record)
            live.pause_records.append(record)
            live.pause = None
        live.status = RUNNING
        await self._persist(live, status=RUNNING)
        if live.runner.over:  # ended (time limit) while the participant was away
            await self._finish(live, DONE)
            return
        now = time.monotonic()
        live.last_run_at, live.next_at = now, now + live.period
        if live.pending is not None:
            live.pending.future.cancel()
            live.pending = None
        self._submit(live)
        live.generation += 1
        live.task = asyncio.create_task(self._loop(live, live.generation), name=f"trial-{live.trial_id}")

    async def _detach(self, live: LiveTrial) -> None:
        live.conn = None
        if live.status != RUNNING or self._stopping:
            return
        self._pause(live, "disconnect")
        await self._persist(live, status=PAUSED)
        live.grace = asyncio.create_task(self._grace(live))

    def _pause(self, live: LiveTrial, reason: str) -> None:
        live.status = PAUSED
        live.runner.elapsed_s += max(0.0, time.monotonic() - live.last_run_at)
        live.generation += 1  # a loop that wakes up sees this and stops
        if live.task is not None and not live.task.done() and live.task is not asyncio.current_task():
            live.task.cancel()  # it is asleep between ticks (its only await while running)
        live.pause = {"reason": reason, "started_at": _now_iso(), "tick": live.runner.state.tick}

    async def _grace(self, live: LiveTrial) -> None:
        await asyncio.sleep(live.runtime.disconnect_grace_s)
        if live.status == PAUSED and live.conn is None:
            log.info("trial %s abandoned after %.0fs without the participant", live.trial_id, live.runtime.disconnect_grace_s)
            await self._finish(live, ABANDONED)

    # -- the tick loop -------------------------------------------------------------------------
    async def _loop(self, live: LiveTrial, generation: int) -> None:
        try:
            while live.status == RUNNING and live.generation == generation:
                delay = live.next_at - time.monotonic()
                if delay > 0:
                    await asyncio.sleep(delay)
                if live.status != RUNNING or live.generation != generation:
                    return
                now = time.monotonic()
                self._tick(live, now, max(0.0, now - live.next_at) * 1000.0)
                if live.runner.over:
                    await self._finish(live, DONE)
                    return
                live.next_at += live.period
                if live.next_at < time.monotonic():  # behind schedule: never burst to catch up
                    live.next_at = time.monotonic()
        except asyncio.CancelledError:
            raise
        except Exception:
            log.exception("trial %s: tick loop failed; the trial is paused", live.trial_id)
            if live.status == RUNNING:
                self._pause(live, "server_error")
                if live.conn is not None:
                    live.conn.send(error_message("server_error", "the trial stopped on a server error"))
                    live.conn.close(1011, "server error")

    def _tick(self, live: LiveTrial, now: float, lateness_ms: float) -> None:
        runner = live.runner
        runner.elapsed_s += max(0.0, now - live.last_run_at)
        live.last_run_at = now
        limit = live.runtime.time_limit_s
        time_up = limit is not None and runner.elapsed_s >= limit
        result, planner_ms, error = self._collect(live)
        robot = runner.robot_move(result, planner_ms=planner_ms, error=error)
        human = runner.human_move()
        extra: dict[str, Any] = {}
        if live.pause_records:
            extra["pauses"], live.pause_records = live.pause_records, []
        if robot.deadline_miss:
            live.deadline_misses += 1
        row = runner.advance(human, robot, lateness_ms=lateness_ms, time_up=time_up, extra=extra)
        row["robot_info"] = _jsonable(row["robot_info"])
        live.rows.append({"tick": row["tick"], "payload": row})
        live.last_decision = {k: row[k] for k in ("planner_ms", "planner_compute_ms", "deadline_miss", "fallback")}
        if not runner.over:
            self._submit(live, deadline=live.next_at + live.period - live.margin)
        if live.conn is not None:
            live.conn.send(self._frame(live))
        self._broadcast_admin(live, lateness_ms=lateness_ms)

    def _submit(self, live: LiveTrial, deadline: float | None = None) -> None:
        request = live.runner.decision_request()
        if deadline is None:
            deadline = live.next_at - live.margin
        future = self.pool.submit(live.spec, request, live.spec.budget_seconds(), deadline)
        pending = PendingDecision(future=future, tick=request.tick, submitted=time.monotonic())

        def answered(_: asyncio.Future[DecisionResult | None], p: PendingDecision = pending) -> None:
            p.answered = time.monotonic()

        future.add_done_callback(answered)
        live.pending = pending

    def _collect(self, live: LiveTrial) -> tuple[DecisionResult | None, float | None, str | None]:
        pending, live.pending = live.pending, None
        if pending is None:
            return None, None, "no decision requested"
        future = pending.future
        if not future.done():
            future.cancel()  # still queued: dropped; already running: its answer is ignored
            return None, None, None
        if future.cancelled():
            return None, None, "cancelled"
        exc = future.exception()
        if exc is not None:
            log.warning("trial %s: planner failed: %r", live.trial_id, exc)
            return None, None, f"{type(exc).__name__}: {exc}"[:500]
        result = future.result()
        if result is None or result.tick != live.runner.state.tick:
            return None, None, None
        answered = pending.answered if pending.answered is not None else pending.submitted
        return result, (answered - pending.submitted) * 1000.0, None

    def _frame(self, live: LiveTrial) -> dict[str, Any]:
        status = "done" if live.runner.over else "running"
        return live.runner.frame(status=status, time_limit_s=live.runtime.time_limit_s)

    # -- the end -------------------------------------------------------------------------------
    async def _finish(self, live: LiveTrial, status: str) -> None:
        live.status = status
        live.generation += 1
        if live.grace is not None and asyncio.current_task() is not live.grace:
            live.grace.cancel()
        if live.pending is not None:
            live.pending.future.cancel()
            live.pending = None
        extra = {
            "pause_log": list(live.runner.pauses),
            "memory_restored": live.runner.memory_restored,
            "planner_pool_restarts": self.pool.restarts,
        }
        for attempt in range(FINISH_ATTEMPTS):
            async with self._write_lock:
                rows, live.rows = live.rows, []
                snapshot = self._snapshot(live)
                try:
                    message = await asyncio.to_thread(self._finish_sync, live, rows, snapshot, status, extra)
                    break
                except Exception:
                    live.rows = rows + live.rows  # kept for the next attempt
                    log.exception("trial %s: storing its end failed (attempt %d)", live.trial_id, attempt + 1)
            await asyncio.sleep(0.5 * 2**attempt)
        else:
            # The database is gone: the unsaved last ticks are dropped, the participant is told,
            # and the trial resumes from its last stored tick when they reconnect.
            if live.conn is not None:
                live.conn.send(error_message("server_error", "the end of this trial could not be saved"))
                live.conn.close(1011, "server error")
            self.live.pop(live.trial_id, None)
            return
        self.live.pop(live.trial_id, None)
        self._attach_locks.pop(live.trial_id, None)
        if live.conn is not None:
            live.conn.send(message)
        self._broadcast_admin(live, lateness_ms=None)
        for spectator in self.spectators.get(live.trial_id, set()):
            spectator.send(message)

    def _finish_sync(
        self,
        live: LiveTrial,
        rows: list[dict[str, Any]],
        snapshot: dict[str, Any],
        status: str,
        extra: dict[str, Any],
    ) -> dict[str, Any]:
        with self.db.session() as session:
            trial_store.append_events(session, trial_id=live.trial_id, rows=rows)
            trial_store.update_trial_progress(
                session, trial_id=live.trial_id, last_tick=live.runner.state.tick, last_state=snapshot
            )
            stored = [e.payload for e in trial_store.list_events(session, trial_id=live.trial_id, limit=MAX_EVENTS)]
            metrics = {**trial_metrics(stored), **extra}
            trial_store.finish_trial(session, trial_id=live.trial_id, status=status, metrics=metrics)
            session.commit()
            summary = participant_summary(metrics, orders=live.runner.state.orders)
            participant = session.get(Participant, live.runtime.participant_id)
            assert participant is not None
            progress = flow.progress(session, participant=participant)
        return self._trial_end_message(live.trial_id, status, live.runner.state.tick, summary, progress)

    # -- persistence ---------------------------------------------------------------------------
    def _snapshot(self, live: LiveTrial) -> dict[str, Any]:
        snap = live.runner.snapshot()
        snap["saved_at"] = _now_iso()
        if live.pause is not None:
            snap["paused"] = dict(live.pause)
        return snap

    async def _persist(self, live: LiveTrial, *, status: str | None) -> None:
        """Write this trial's pending rows and resume point now (and its status, if given)."""
        async with self._write_lock:
            rows, live.rows = live.rows, []
            batch = [(live.trial_id, rows, self._snapshot(live), status, live.runner.state.tick)]
            try:
                await asyncio.to_thread(self._write_batch, batch)
            except Exception:
                live.rows = rows + live.rows
                raise

    async def _flush_forever(self) -> None:
        while True:
            await asyncio.sleep(self.flush_interval)
            try:
                await self.flush()
            except Exception:
                log.exception("flushing trial events failed; retrying")

    async def flush(self) -> None:
        async with self._write_lock:
            taken: list[tuple[LiveTrial, list[dict[str, Any]]]] = []
            batch = []
            for live in self.live.values():
                if live.rows and live.status in (RUNNING, PAUSED):
                    rows, live.rows = live.rows, []
                    taken.append((live, rows))
                    batch.append((live.trial_id, rows, self._snapshot(live), None, live.runner.state.tick))
            if not batch:
                return
            try:
                await asyncio.to_thread(self._write_batch, batch)
            except Exception:
                for live, rows in taken:  # keep them for the next try, in order
                    live.rows = rows + live.rows
                raise

    def _write_batch(self, batch: list[tuple[str, list[dict[str, Any]], dict[str, Any], str | None, int]]) -> None:
        """One transaction for every trial's new rows; per trial on a conflict (a tick already
        stored, e.g. a retried batch whose first commit did land)."""
        try:
            with self.db.session() as session:
                for trial_id, rows, snapshot, status, tick in batch:
                    self._write_one(session, trial_id, rows, snapshot, status, tick)
                session.commit()
        except IntegrityError:
            for item in batch:
                with self.db.session() as session:
                    trial_id, rows, snapshot, status, tick = item
                    stored = trial_store.get_trial(session, trial_id=trial_id)
                    done_tick = stored.last_tick if stored and stored.last_tick is not None else 0
                    rows = [r for r in rows if int(r["tick"]) >= done_tick]
                    self._write_one(session, trial_id, rows, snapshot, status, tick)
                    session.commit()

    @staticmethod
    def _write_one(session: Any, trial_id: str, rows: list[dict[str, Any]], snapshot: dict[str, Any],
                   status: str | None, tick: int) -> None:
        trial_store.append_events(session, trial_id=trial_id, rows=rows)
        trial_store.update_trial_progress(session, trial_id=trial_id, status=status, last_tick=tick, last_state=snapshot)

    # -- admin live view -----------------------------------------------------------------------
    async def serve_admin(self, websocket: WebSocket, trial_id: str, token: str | None) -> None:
        await websocket.accept()
        conn = Connection(websocket)
        conn.start()
        try:
            if not token or not token_matches(token, self.app_state.admin_token_hash):
                conn.send(error_message("unauthorized", "admin token required (?token=)"))
                conn.close(CLOSE_UNAUTHORIZED, "unauthorized")
                await conn.wait_closed()
                return
            exists = await asyncio.to_thread(self._trial_status, trial_id)
            if exists is None:
                conn.send(error_message("not_found", "no such trial"))
                conn.close(CLOSE_NOT_FOUND, "not found")
                await conn.wait_closed()
                return
            self.spectators.setdefault(trial_id, set()).add(conn)
            live = self.live.get(trial_id)
            if live is not None:
                conn.send(self._admin_frame(live, lateness_ms=None))
            else:
                status, last_tick = exists
                conn.send({"type": "admin_status", "trial_id": trial_id, "status": status, "tick": last_tick})
            await self._admin_read_loop(websocket, conn)
        finally:
            self.spectators.get(trial_id, set()).discard(conn)
            conn.close()
            await conn.wait_closed(timeout=1.0)
            conn.cancel()

    def _trial_status(self, trial_id: str) -> tuple[str, int | None] | None:
        with self.db.session() as session:
            trial = trial_store.get_trial(session, trial_id=trial_id)
            return None if trial is None else (trial.status, trial.last_tick)

    async def _admin_read_loop(self, websocket: WebSocket, conn: Connection) -> None:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            if not conn.limiter.allow():
                conn.send(error_message("rate_limited", "too many messages; slow down"))
                continue
            text = message.get("text")
            try:
                parsed = parse_client_message(text if text is not None else message.get("bytes"))
                if not isinstance(parsed, PingMessage):
                    raise MessageError("read_only", "the admin live view only watches")
            except MessageError as exc:
                conn.send(error_message(exc.code, exc.message))

    def _admin_frame(self, live: LiveTrial, *, lateness_ms: float | None) -> dict[str, Any]:
        return live.runner.admin_frame(
            trial_id=live.trial_id,
            status=live.status,
            planner=live.runtime.planner,
            planner_effective=live.runtime.planner_effective,
            extra={
                "lateness_ms": None if lateness_ms is None else round(lateness_ms, 3),
                "deadline_misses": live.deadline_misses,
                "connected": live.conn is not None,
                "tick_hz": live.runtime.tick_hz,
                **live.last_decision,
            },
        )

    def _broadcast_admin(self, live: LiveTrial, *, lateness_ms: float | None) -> None:
        watchers = self.spectators.get(live.trial_id)
        if watchers:
            frame = self._admin_frame(live, lateness_ms=lateness_ms)
            for conn in watchers:
                conn.send(frame)


