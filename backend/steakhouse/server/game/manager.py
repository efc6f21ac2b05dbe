"""The live trials of one server process: who may open a trial's socket, loading a trial into
memory, which socket plays it, startup and shutdown.

The parts: transport.py (accept, the one receive loop, the admin watchers), lifecycle.py
(resume, tick loop, pause, finish, writes), storage.py (the database work). This module joins
them: a participant socket is authorized, its trial loaded (or found in memory), and the newest
socket plays it: each socket has a sequence number from its accept, and one that a newer socket
overtook while its token was being checked is refused instead of taking the trial back.

Disconnect: the trial pauses (the world does not advance) for the study's grace window;
reconnecting with the same token resumes at the same tick, the pause is recorded on the next
row and in the resume point. Past the window the trial is abandoned, its data kept. After a
crash, trials left 'running' become 'paused' at startup and resume from their stored state
(checked by replaying the stored events) when the participant reconnects.

Several instances (store/leases.py): a trial is loaded only under this instance's lease; a
socket for a trial another live instance runs is closed with 4503 (try again), and so is one
that needs the database while it is unreachable. Once a second, a sweep finds unfinished trials
that no instance runs (their instance stopped or died) and gives them grace timers here.
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import logging
import sys
import time

from sqlalchemy.exc import DBAPIError
from starlette.websockets import WebSocket

from steakhouse.server.game.connection import (
    CLOSE_CONFLICT,
    CLOSE_NOT_FOUND,
    CLOSE_REPLACED,
    CLOSE_RETRY,
    CLOSE_UNAUTHORIZED,
    Connection,
    RateLimiter,
)
from steakhouse.server.game.lifecycle import FLUSH_INTERVAL_S, PAUSED, RUNNING, TrialLifecycle
from steakhouse.server.game.live import LiveTrial
from steakhouse.server.game.messages import (
    InterruptMessage,
    MessageError,
    PingMessage,
    ReadyMessage,
    SubtaskMessage,
    error_message,
)
from steakhouse.server.game.planner_pool import PlannerPool, PolicySpec, build_kitchen
from steakhouse.server.game.sim_clock import check_database
from steakhouse.server.game.storage import TrialStorage, TrialUnavailable
from steakhouse.server.game.transport import ClientMessage, Handler, Watchers, accepted, read_only, receive_loop, refuse
from steakhouse.server.game.trial_runner import TrialRunner
from steakhouse.server.game.trial_time import RunClock
from steakhouse.server.instance import default_instance_id, is_sqlite
from steakhouse.server.services.auth import token_matches
from steakhouse.server.services.trial_params import TrialRuntime
from steakhouse.server.state import AppState
from steakhouse.store import trials as trial_store
from steakhouse.store.leases import Lease, LeaseHeld
from steakhouse.store.presence import Presence

log = logging.getLogger(__name__)

REPLACED = "a newer connection took over this trial"
SWEEP_INTERVAL_S = 1.0
DB_UNAVAILABLE = "the database is briefly unavailable; retrying"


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
        self.settings = app_state.settings
        self.storage = TrialStorage(app_state.db, app_state.settings, app_state.planner_names)
        self.pool = pool or PlannerPool()
        self.watchers = Watchers()
        self.trials = TrialLifecycle(
            self.storage, self.pool, self.watchers, flush_interval=flush_interval, on_gone=self._gone
        )
        self._trial_locks: dict[str, asyncio.Lock] = {}  # attach/detach of one trial, in turn
        self._dormant: dict[str, asyncio.Task[None]] = {}  # grace timers of trials not in memory
        self._warming: asyncio.Task[None] | None = None
        self._sweeper: asyncio.Task[None] | None = None
        self._tasks: set[asyncio.Task[None]] = set()  # rounds being started (kept from the GC)
        self.instance_id = self.settings.instance_id or default_instance_id(self.settings.port)
        # SQLite: `steakhouse serve` holds the file's instance lock, so this is the only one.
        self.only_instance = is_sqlite(self.settings.resolved_database_url)
        # Held before any lease is taken: another instance sees at once when this one is gone.
        self.presence = Presence(app_state.db.engine, self.instance_id)
        self.sim_clock = app_state.sim_clock  # a pilot's in-process server only (sim_clock.py)
        if self.sim_clock is not None:
            check_database(self.settings.resolved_database_url)

    @property
    def live(self) -> dict[str, LiveTrial]:
        return self.trials.live

    # -- startup and shutdown ------------------------------------------------------------------
    async def start(self) -> None:
        log.info("instance %s", self.instance_id)
        await asyncio.to_thread(self.presence.hold)
        await asyncio.to_thread(self.storage.recover, self.instance_id, only_instance=self.only_instance)
        found = await self._sweep()
        if found:
            log.info("%d unfinished trials paused, awaiting their participants", found)
        tune_for_latency()
        self._warming = asyncio.create_task(self._warm_up(), name="planner-warm-up")
        self.trials.start()
        self._sweeper = asyncio.create_task(self._sweep_forever(), name="lease-sweeper")

    async def _sweep(self) -> int:
        """Start a grace timer for every unfinished trial that no instance runs (its instance
        stopped, crashed or restarted): abandoned if nobody comes back for it in time."""
        stale = await asyncio.to_thread(self.storage.sweep, self.instance_id)
        new = [(t, g) for t, g in stale if t not in self.live and t not in self._dormant]
        for trial_id, grace_s in new:
            self._dormant[trial_id] = asyncio.create_task(self._dormant_grace(trial_id, grace_s))
        return len(new)

    async def _sweep_forever(self) -> None:
        while True:
            await asyncio.sleep(SWEEP_INTERVAL_S)
            try:
                await asyncio.to_thread(self.presence.keep)
                await self._sweep()
                self.trials.health.succeeded()
            except Exception as exc:
                self.trials.health.failed(exc)
                log.warning("looking for trials without an instance failed: %s", exc)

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
            log.error(
                "planner %r on %s cannot start; its trials will be refused: %s", spec.planner, spec.layout, problem
            )

    async def _pool_ready(self) -> None:
        if self._warming is not None:
            try:
                await asyncio.shield(self._warming)
            except Exception:
                log.exception("planner warm-up failed; trials build their planners on demand")
            self._warming = None

    async def stop(self) -> None:
        """Graceful shutdown: running trials pause (resumable after restart), rows are written."""
        for task in self._dormant.values():
            task.cancel()
        if self._sweeper is not None:
            self._sweeper.cancel()
        if self._warming is not None:
            self._warming.cancel()
        await self.trials.stop()
        self.watchers.close_all(1012, "server restart")
        await self.pool.shutdown()
        await asyncio.to_thread(self.presence.release)

    async def _dormant_grace(self, trial_id: str, grace_s: float) -> None:
        await asyncio.sleep(grace_s)
        self._dormant.pop(trial_id, None)
        if trial_id not in self.live:
            await asyncio.to_thread(self.storage.abandon_stored, trial_id, self.instance_id, unseen_s=grace_s)

    def _gone(self, trial_id: str) -> None:
        self._trial_locks.pop(trial_id, None)

    def _lock(self, trial_id: str) -> asyncio.Lock:
        return self._trial_locks.setdefault(trial_id, asyncio.Lock())

    # -- participant socket --------------------------------------------------------------------
    async def serve_participant(self, websocket: WebSocket, trial_id: str, token: str | None) -> None:
        async with accepted(websocket) as conn:
            if self.sim_clock is not None:
                # A tick per acknowledgement: as many messages a second as the machine allows.
                conn.limiter = RateLimiter(rate=float("inf"), burst=float("inf"))
            live: LiveTrial | None = None
            try:
                runtime = await asyncio.to_thread(self.storage.authorize, trial_id, token)
                if runtime.status in trial_store.FINISHED:
                    conn.send(await asyncio.to_thread(self.storage.stored_trial_end, trial_id))
                else:
                    live = await self._attach(runtime, conn)
            except TrialUnavailable as exc:
                await refuse(conn, exc.code, exc.message, exc.close_code)
                return
            except DBAPIError as exc:
                log.warning("trial %s: socket refused, database unavailable: %s", trial_id, exc)
                await refuse(conn, "database_unavailable", DB_UNAVAILABLE, CLOSE_RETRY)
                return
            try:
                await receive_loop(websocket, conn, self._participant_input(conn, live))
            finally:
                if live is not None:
                    await self._detach(live, conn)

    def _participant_input(self, conn: Connection, live: LiveTrial | None) -> Handler:
        def handle(message: ClientMessage) -> None:
            if live is not None and live.conn is not conn:
                raise MessageError("replaced", REPLACED)
            if live is None or live.over:
                raise MessageError("trial_finished", "this trial is over")
            if isinstance(message, ReadyMessage):
                if live.awaiting_ready:
                    task = asyncio.create_task(self._start_round(live, by="participant"))
                    self._tasks.add(task)
                    task.add_done_callback(self._tasks.discard)
                return  # a second Start, or one after the time-out: the round already runs
            if live.awaiting_ready and isinstance(message, SubtaskMessage | InterruptMessage):
                raise MessageError("not_started", "the round starts when you press Start")
            if isinstance(message, SubtaskMessage):
                live.runner.pick(message.name)
            elif isinstance(message, InterruptMessage):
                live.runner.interrupt(message.action)
            elif isinstance(message, PingMessage) and message.tick is not None and live.simulated:
                live.replies.note(message.tick)
            # else a ping, a keep-alive: nothing to do

        return handle

    async def _attach(self, runtime: TrialRuntime, conn: Connection) -> LiveTrial:
        async with self._lock(runtime.trial_id):
            live = self.live.get(runtime.trial_id)
            if live is None:
                live = await self._load(runtime)
                self.live[runtime.trial_id] = live
            if live.over:
                raise TrialUnavailable("trial_finished", "this trial is over", CLOSE_CONFLICT)
            if conn.seq < live.conn_seq:
                # A socket accepted after this one already took the trial while this one's token
                # was being checked: this one is the stale one (its client has moved on).
                raise TrialUnavailable("replaced", REPLACED, CLOSE_REPLACED)
            old, live.conn, live.conn_seq = live.conn, conn, conn.seq
            if old is not None:
                old.send(error_message("replaced", REPLACED))
                old.close(CLOSE_REPLACED, "replaced by a newer connection")
            dormant = self._dormant.pop(runtime.trial_id, None)
            if dormant is not None:
                dormant.cancel()
            self.trials.reconnected(live)
            if live.awaiting_ready:  # first, so the client knows before the frame it must not act
                conn.send(live.ready_message())
            conn.send(live.frame())
            if live.awaiting_ready:
                if live.ready_timer is None or live.ready_timer.done():
                    live.ready_timer = asyncio.create_task(self._ready_timeout(live))
                return live
            if live.status != RUNNING:
                try:
                    await self.trials.resume(live)
                except BaseException:  # the database failed: paused, waiting for a socket
                    live.conn = None
                    self.trials.start_grace(live)
                    raise
            return live

    async def _start_round(self, live: LiveTrial, *, by: str) -> None:
        """The ready step ends (the participant's Start, or the time-out): the clock starts."""
        async with self._lock(live.trial_id):
            if not live.awaiting_ready or live.conn is None:
                return
            live.awaiting_ready = False
            if live.ready_timer is not None and live.ready_timer is not asyncio.current_task():
                live.ready_timer.cancel()
            live.ready_timer = None
            live.ready_info = {"waited_s": round(time.monotonic() - live.ready_since, 3), "started_by": by}
            live.conn.send({"type": "round_start", "started_by": by})
            try:
                await self.trials.resume(live)
            except Exception as exc:  # the database failed: paused, as a failed resume on connect
                log.warning("trial %s: starting the round failed: %s", live.trial_id, exc)
                if live.conn is not None:
                    live.conn.send(error_message("database_unavailable", DB_UNAVAILABLE))
                    live.conn.close(CLOSE_RETRY, "database_unavailable")

    async def _ready_timeout(self, live: LiveTrial) -> None:
        left = live.runtime.ready_timeout_s - (time.monotonic() - live.ready_since)
        await asyncio.sleep(max(0.0, left))
        await self._start_round(live, by="timeout")

    async def _detach(self, live: LiveTrial, conn: Connection) -> None:
        async with self._lock(live.trial_id):
            if live.conn is not conn:
                return  # replaced: the newer socket plays on
            live.conn = None
            if live.awaiting_ready:
                # Gone before Start: the round never began; nothing runs until a socket is back
                # (the time-out counts on from the first connect), and a grace timer as for a pause.
                if live.ready_timer is not None:
                    live.ready_timer.cancel()
                    live.ready_timer = None
                self.trials.start_grace(live)
                return
            await self.trials.disconnected(live)

    async def _load(self, runtime: TrialRuntime) -> LiveTrial:
        """The trial in memory under this instance's lease (TrialUnavailable if another live
        instance runs it: the client retries, and gets it once that one lets it go)."""
        try:
            lease, status = await asyncio.to_thread(self.storage.acquire, runtime.trial_id, self.instance_id)
        except LeaseHeld as exc:
            raise TrialUnavailable(
                "owned_elsewhere", "another server runs this trial right now; retrying", CLOSE_RETRY
            ) from exc
        try:
            return await self._build(runtime, lease, status)
        except BaseException:
            with contextlib.suppress(Exception):
                await asyncio.to_thread(self.storage.release, lease)
            raise

    async def _build(self, runtime: TrialRuntime, lease: Lease, status: str) -> LiveTrial:
        if status in trial_store.FINISHED:
            raise TrialUnavailable("trial_finished", "this trial is over", CLOSE_CONFLICT)
        spec = PolicySpec.of(
            layout=runtime.layout,
            layouts_dir=self.settings.layouts_dir,
            fov_degrees=runtime.fov_degrees,
            kb_delay=runtime.kb_delay,
            planner=runtime.planner,
            params=runtime.planner_params,
        )
        kitchen = await asyncio.to_thread(build_kitchen, spec)
        await self._pool_ready()
        try:
            await self.pool.prepare(spec)
        except Exception as exc:
            log.error("trial %s: planner %r cannot start: %s", runtime.trial_id, spec.planner, exc)
            raise TrialUnavailable(
                "planner_unavailable",
                "the robot for this trial cannot start; please tell the researchers",
                CLOSE_CONFLICT,
            ) from None
        runner = TrialRunner(kitchen, seed=runtime.seed, max_ticks=runtime.horizon or kitchen.layout.horizon)
        live = LiveTrial(runtime=runtime, runner=runner, spec=spec, status=PAUSED, lease=lease)
        if status == trial_store.PENDING and runtime.ready_timeout_s > 0:
            live.awaiting_ready, live.ready_since = True, time.monotonic()
        if self.sim_clock is not None:
            live.simulated, live.clock = True, self.sim_clock.run_clock(runtime.tick_hz)
        if status != trial_store.PENDING:
            try:
                resumed = await asyncio.to_thread(self.storage.rebuild, runtime, runner)
            except ValueError as exc:
                log.error("trial %s cannot be resumed: %s", runtime.trial_id, exc)
                await asyncio.to_thread(self.storage.mark_interrupted, lease)
                raise TrialUnavailable(
                    "trial_interrupted", "this trial cannot be resumed; its data is kept", CLOSE_CONFLICT
                ) from None
            live.runner, live.pauses = resumed.runner, resumed.pauses
            live.clock = (
                RunClock(resumed.elapsed_s)
                if self.sim_clock is None
                else self.sim_clock.run_clock(runtime.tick_hz, resumed.elapsed_s)
            )
        return live

    # -- admin live view -----------------------------------------------------------------------
    async def serve_admin(self, websocket: WebSocket, trial_id: str, token: str | None) -> None:
        async with accepted(websocket) as conn:
            if not token or not token_matches(token, self.app_state.admin_token_hash):
                await refuse(conn, "unauthorized", "admin token required (?token=)", CLOSE_UNAUTHORIZED)
                return
            try:
                exists = await asyncio.to_thread(self.storage.trial_status, trial_id)
            except DBAPIError:
                await refuse(conn, "database_unavailable", DB_UNAVAILABLE, CLOSE_RETRY)
                return
            if exists is None:
                await refuse(conn, "not_found", "no such trial", CLOSE_NOT_FOUND)
                return
            self.watchers.add(trial_id, conn)
            try:
                live = self.live.get(trial_id)
                if live is not None:
                    conn.send(live.admin_frame(lateness_ms=None, fallback_rate=self.pool.fallbacks.recent_rate))
                else:
                    status, last_tick = exists
                    conn.send({"type": "admin_status", "trial_id": trial_id, "status": status, "tick": last_tick})
                await receive_loop(websocket, conn, read_only)
            finally:
                self.watchers.remove(trial_id, conn)
