"""The live trials of one server process: tick loops, sockets, pause/resume, durable logs.

One asyncio task per running trial ticks at the trial's rate (live.py does one tick). The
planner runs in the worker pool: a decision for the state after a tick is requested right after
that tick and collected at the next one, so it has nearly a whole period; an answer that is not
there by then is a deadline miss (fallback move). The tick loop never awaits the database or a
client: rows collect in memory and a flusher writes every trial's new rows and resume point in
one transaction twice a second (asyncio.to_thread), so a crash loses at most about half a
second of ticks. All database writes of trial data go through one lock, in order.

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
import logging
import sys
import time
import zlib

from starlette.websockets import WebSocket

from steakhouse.server.game.connection import (
    CLOSE_CONFLICT,
    CLOSE_NOT_FOUND,
    CLOSE_REPLACED,
    CLOSE_UNAUTHORIZED,
    Connection,
)
from steakhouse.server.game.live import LiveTrial
from steakhouse.server.game.messages import (
    InterruptMessage,
    MessageError,
    PingMessage,
    SubtaskMessage,
    error_message,
    parse_client_message,
)
from steakhouse.server.game.planner_pool import PlannerPool, PolicySpec, build_kitchen
from steakhouse.server.game.storage import TrialStorage, TrialUnavailable, Write
from steakhouse.server.game.trial_runner import TrialRunner
from steakhouse.server.services.auth import token_matches
from steakhouse.server.services.trial_params import TrialRuntime
from steakhouse.server.state import AppState
from steakhouse.store import trials as trial_store

log = logging.getLogger(__name__)

RUNNING, PAUSED, DONE, ABANDONED = trial_store.RUNNING, trial_store.PAUSED, trial_store.DONE, trial_store.ABANDONED
FLUSH_INTERVAL_S = 0.5
FINISH_ATTEMPTS = 5


def tune_for_latency() -> None:
    """Process settings for a steady tick: measured, without them a 10-trial server at 5 Hz
    had ticks 100-230 ms late. A full garbage collection walked every object the imports made
    (gc.freeze moves them out of the collector's way); and a database write in a worker thread
    held the GIL for the default 5 ms switch interval each time the tick loop wanted it back."""
    gc.freeze()
    sys.setswitchinterval(0.001)


def _phase(trial_id: str) -> float:
    """A fixed fraction of a period, in [0, 1), by trial: trials that start together (a lab
    session, a benchmark) would otherwise tick at the same instants, and the last one of each
    burst would run late by the others' work."""
    return (zlib.crc32(trial_id.encode()) % 64) / 64.0


class TrialManager:
    def __init__(
        self,
        app_state: AppState,
        *,
        pool: PlannerPool | None = None,
        flush_interval: float = FLUSH_INTERVAL_S,
    ) -> None:
        self.app_state = app_state
        self.settings = app_state.settings
        self.storage = TrialStorage(app_state.db, app_state.settings, app_state.planner_names)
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
        recovered = await asyncio.to_thread(self.storage.recover)
        for trial_id, grace_s in recovered:
            self._dormant[trial_id] = asyncio.create_task(self._dormant_grace(trial_id, grace_s))
        if recovered:
            log.info("%d unfinished trials paused, awaiting their participants", len(recovered))
        tune_for_latency()
        self._warming = asyncio.create_task(self._warm_up(), name="planner-warm-up")
        self._flusher = asyncio.create_task(self._flush_forever(), name="trial-flusher")

    async def _warm_up(self) -> None:
        """Build every known study's kitchens and policies (here and in each planner worker),
        so the first trials do not pay for it mid-game. In the background: the server answers
        at once, and a trial that starts before this is done waits for it."""
        specs = await asyncio.to_thread(self.storage.known_specs)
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
            live.drop_decision()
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
            if live.status == PAUSED:  # (one ending right now is written by its _finish)
                with contextlib.suppress(Exception):
                    await self._persist(live, status=PAUSED)
        for conns in self.spectators.values():
            for conn in conns:
                conn.close(1012, "server restart")
        await self.pool.shutdown()

    async def _dormant_grace(self, trial_id: str, grace_s: float) -> None:
        await asyncio.sleep(grace_s)
        self._dormant.pop(trial_id, None)
        if trial_id not in self.live:
            async with self._write_lock:
                await asyncio.to_thread(self.storage.abandon_stored, trial_id)

    # -- participant socket --------------------------------------------------------------------
    async def serve_participant(self, websocket: WebSocket, trial_id: str, token: str | None) -> None:
        await websocket.accept()
        conn = Connection(websocket)
        conn.start()
        live: LiveTrial | None = None
        try:
            try:
                runtime = await asyncio.to_thread(self.storage.authorize, trial_id, token)
                if runtime.status in trial_store.FINISHED:
                    conn.send(await asyncio.to_thread(self.storage.stored_trial_end, trial_id))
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
            conn.send(live.frame())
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
        runner = TrialRunner(kitchen, seed=runtime.seed, max_ticks=runtime.horizon or kitchen.layout.horizon)
        pause = None
        if runtime.status != trial_store.PENDING:
            try:
                runner, pause = await asyncio.to_thread(self.storage.rebuild, runtime, runner)
            except ValueError as exc:
                log.error("trial %s cannot be resumed: %s", runtime.trial_id, exc)
                await asyncio.to_thread(self.storage.mark_interrupted, runtime.trial_id)
                raise TrialUnavailable(
                    "trial_interrupted", "this trial cannot be resumed; its data is kept", CLOSE_CONFLICT
                ) from None
        return LiveTrial(runtime=runtime, runner=runner, spec=spec, status=PAUSED, pause=pause)

    async def _resume(self, live: LiveTrial) -> None:
        live.end_pause()
        live.status = RUNNING
        await self._persist(live, status=RUNNING)
        if live.runner.over:  # ended (time limit) while the participant was away
            await self._finish(live, DONE)
            return
        now = time.monotonic()
        live.last_run_at, live.next_at = now, now + live.period * (1.0 + _phase(live.trial_id))
        # Always a fresh request: one made before the pause may have run out of time meanwhile.
        live.request_decision(self.pool, deadline=live.next_at - live.margin)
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
        live.generation += 1  # a loop that wakes up sees this and stops
        if live.task is not None and not live.task.done() and live.task is not asyncio.current_task():
            live.task.cancel()  # it is asleep between ticks (its only await while running)
        live.begin_pause(reason)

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
                lateness_ms = max(0.0, now - live.next_at) * 1000.0
                live.tick(self.pool, now, lateness_ms)
                self._broadcast_admin(live, lateness_ms=lateness_ms)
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

    # -- the end -------------------------------------------------------------------------------
    async def _finish(self, live: LiveTrial, status: str) -> None:
        live.status = status
        live.generation += 1
        if live.grace is not None and asyncio.current_task() is not live.grace:
            live.grace.cancel()
        live.drop_decision()
        extra = {
            "pause_log": list(live.runner.pauses),
            "memory_restored": live.runner.memory_restored,
            "planner_pool_restarts": self.pool.restarts,
        }
        for attempt in range(FINISH_ATTEMPTS):
            async with self._write_lock:
                write = live.take_write()
                try:
                    message = await asyncio.to_thread(
                        self.storage.finish,
                        write,
                        participant_id=live.runtime.participant_id,
                        status=status,
                        orders=live.runner.state.orders,
                        extra=extra,
                    )
                    break
                except Exception:
                    live.put_back(write)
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

    # -- persistence ---------------------------------------------------------------------------
    async def _persist(self, live: LiveTrial, *, status: str | None) -> None:
        """Write this trial's unsaved rows and resume point now (and its status, if given)."""
        async with self._write_lock:
            write = live.take_write(status)
            try:
                await asyncio.to_thread(self.storage.write, [write])
            except Exception:
                live.put_back(write)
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
            taken: list[tuple[LiveTrial, Write]] = [
                (live, live.take_write()) for live in self.live.values() if live.rows and live.status in (RUNNING, PAUSED)
            ]
            if not taken:
                return
            try:
                await asyncio.to_thread(self.storage.write, [w for _, w in taken])
            except Exception:
                for live, write in taken:  # kept for the next try, in order
                    live.put_back(write)
                raise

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
            exists = await asyncio.to_thread(self.storage.trial_status, trial_id)
            if exists is None:
                conn.send(error_message("not_found", "no such trial"))
                conn.close(CLOSE_NOT_FOUND, "not found")
                await conn.wait_closed()
                return
            self.spectators.setdefault(trial_id, set()).add(conn)
            live = self.live.get(trial_id)
            if live is not None:
                conn.send(live.admin_frame(lateness_ms=None))
            else:
                status, last_tick = exists
                conn.send({"type": "admin_status", "trial_id": trial_id, "status": status, "tick": last_tick})
            await self._admin_read_loop(websocket, conn)
        finally:
            watchers = self.spectators.get(trial_id, set())
            watchers.discard(conn)
            if not watchers:
                self.spectators.pop(trial_id, None)
            conn.close()
            await conn.wait_closed(timeout=1.0)
            conn.cancel()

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

    def _broadcast_admin(self, live: LiveTrial, *, lateness_ms: float | None) -> None:
        watchers = self.spectators.get(live.trial_id)
        if watchers:
            frame = live.admin_frame(lateness_ms=lateness_ms)
            for conn in watchers:
                conn.send(frame)
