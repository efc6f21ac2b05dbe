"""What happens to a live trial between its first frame and its end: resume, the tick loop,
pause, finish, and the writes (periodic flush, status changes, the end).

One asyncio task per running trial ticks at the trial's rate (live.py does one tick). The
planner runs in the worker pool: a decision for the state after a tick is requested right after
that tick and collected at the next one, so it has nearly a whole period; an answer that is not
there by then is a deadline miss (fallback move). The tick loop never awaits the database or a
client: rows collect in memory and a flusher writes every trial's new rows and resume point in
one transaction twice a second (asyncio.to_thread), so a crash loses at most about half a
second of ticks. All database writes of trial data go through one lock, in order.

A trial's status has one source, `LiveTrial.status` (and `LiveTrial.over` for "is it over");
its pauses one, `LiveTrial.pauses`; its running time one, `LiveTrial.clock`. Sockets are the
transport's (transport.py); this module only sends to the trial's current connection.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
import zlib
from collections.abc import Callable

from steakhouse.server.game.connection import CLOSE_RETRY
from steakhouse.server.game.live import LiveTrial
from steakhouse.server.game.messages import error_message
from steakhouse.server.game.planner_pool import PlannerPool
from steakhouse.server.game.sim_clock import TickedRunClock
from steakhouse.server.game.storage import TrialStorage, Write
from steakhouse.server.game.transport import Watchers
from steakhouse.store import trials as trial_store
from steakhouse.store.leases import LEASE_S, Lease, LeaseLost

log = logging.getLogger(__name__)

RUNNING, PAUSED, DONE, ABANDONED = trial_store.RUNNING, trial_store.PAUSED, trial_store.DONE, trial_store.ABANDONED
FLUSH_INTERVAL_S = 0.5
MAX_FLUSH_BACKOFF_S = 5.0
# Leases not confirmed for this long (the process was frozen or starved): the next frame waits
# for a write that proves the lease is still this instance's. Half the lease leaves room for
# the instances' clocks to differ (expiry is wall-clock, checked by the taker).
CONFIRM_AFTER_S = LEASE_S / 2


def _phase(trial_id: str) -> float:
    """A fixed fraction of a period, in [0, 1), by trial: trials that start together (a lab
    session, a benchmark) would otherwise tick at the same instants, and the last one of each
    burst would run late by the others' work."""
    return (zlib.crc32(trial_id.encode()) % 64) / 64.0


class DatabaseHealth:
    """Whether this instance's last contact with the database worked (for /healthz)."""

    def __init__(self) -> None:
        self.failing_since: float | None = None
        self.last_error: str | None = None

    @property
    def ok(self) -> bool:
        return self.failing_since is None

    def succeeded(self) -> None:
        if self.failing_since is not None:
            log.warning("database reachable again after %.1fs", time.monotonic() - self.failing_since)
        self.failing_since, self.last_error = None, None

    def failed(self, exc: BaseException) -> None:
        if self.failing_since is None:
            self.failing_since = time.monotonic()
        self.last_error = f"{type(exc).__name__}: {exc}"[:300]


class TrialLifecycle:
    def __init__(
        self,
        storage: TrialStorage,
        pool: PlannerPool,
        watchers: Watchers,
        *,
        flush_interval: float = FLUSH_INTERVAL_S,
        on_gone: Callable[[str], None] = lambda trial_id: None,
    ) -> None:
        self.storage, self.pool, self.watchers = storage, pool, watchers
        self.flush_interval = flush_interval
        self.on_gone = on_gone  # a trial left memory (ended, or could not be saved)
        self.live: dict[str, LiveTrial] = {}
        self.health = DatabaseHealth()
        self.stopping = False
        self._write_lock = asyncio.Lock()
        self._flusher: asyncio.Task[None] | None = None
        # When every live trial's lease was last renewed by a write that succeeded.
        self.leases_confirmed_at = time.monotonic()

    def start(self) -> None:
        self._flusher = asyncio.create_task(self._flush_forever(), name="trial-flusher")

    # -- running and pausing -------------------------------------------------------------------
    async def resume(self, live: LiveTrial) -> None:
        """Run the trial again; raises (the trial stays paused) when the database fails."""
        if not await self.persist(live, status=RUNNING):
            return  # another instance runs it now
        now = time.monotonic()
        live.end_pause(now)
        live.status = RUNNING
        if live.over:  # ended (time limit) while the participant was away
            await self.finish(live, DONE)
            return
        live.next_at = now + live.period * (1.0 + _phase(live.trial_id))
        # Always a fresh request: one made before the pause may have run out of time meanwhile.
        live.request_decision(self.pool, deadline=live.decision_deadline(live.next_at))
        live.generation += 1
        live.task = asyncio.create_task(self._loop(live, live.generation), name=f"trial-{live.trial_id}")

    def pause(self, live: LiveTrial, reason: str) -> None:
        live.status = PAUSED
        live.generation += 1  # a loop that wakes up sees this and stops
        if live.task is not None and not live.task.done() and live.task is not asyncio.current_task():
            live.task.cancel()  # it is asleep between ticks (its only await while running)
        live.begin_pause(reason)

    async def disconnected(self, live: LiveTrial) -> None:
        """The participant's socket went: pause, store, and wait out the grace window."""
        if live.status != RUNNING or self.stopping:
            return
        self.pause(live, "disconnect")
        try:
            if not await self.persist(live, status=PAUSED):
                return
        except Exception as exc:  # the database is down: paused in memory, stored with the next write
            log.warning("trial %s: storing its pause failed: %s", live.trial_id, exc)
        self.start_grace(live)

    def start_grace(self, live: LiveTrial) -> None:
        if live.grace is None or live.grace.done():
            live.grace = asyncio.create_task(self._grace(live))

    def reconnected(self, live: LiveTrial) -> None:
        if live.grace is not None:
            live.grace.cancel()
            live.grace = None

    async def _grace(self, live: LiveTrial) -> None:
        await asyncio.sleep(live.runtime.disconnect_grace_s)
        if live.status == PAUSED and live.conn is None:
            grace = live.runtime.disconnect_grace_s
            log.info("trial %s abandoned after %.0fs without the participant", live.trial_id, grace)
            await self.finish(live, ABANDONED)

    # -- the tick loop -------------------------------------------------------------------------
    async def _loop(self, live: LiveTrial, generation: int) -> None:
        try:
            while live.status == RUNNING and live.generation == generation:
                if live.simulated:
                    await self._simulated_wait(live)
                else:
                    delay = live.next_at - time.monotonic()
                    if delay > 0:
                        await asyncio.sleep(delay)
                if live.status != RUNNING or live.generation != generation:
                    return
                if time.monotonic() - self.leases_confirmed_at >= CONFIRM_AFTER_S and not await self._still_ours(live):
                    return
                if live.status != RUNNING or live.generation != generation:
                    return
                now = time.monotonic()
                lateness_ms = 0.0 if live.simulated else max(0.0, now - live.next_at) * 1000.0
                if isinstance(live.clock, TickedRunClock):
                    live.clock.advance()  # the simulated clock: one period per tick played
                live.tick(self.pool, now, lateness_ms)
                self.broadcast(live, lateness_ms=lateness_ms)
                if live.over:
                    await self.finish(live, DONE)
                    return
                live.next_at += live.period
                if live.next_at < time.monotonic():  # behind schedule: never burst to catch up
                    live.next_at = now + live.period
                # Always yield, so the sender writes this tick's frame before the next tick can
                # replace it in the outbox (a late loop skipped a frame number: 107 -> 109).
                await asyncio.sleep(0)
        except asyncio.CancelledError:
            raise
        except Exception:
            log.exception("trial %s: tick loop failed; the trial is paused", live.trial_id)
            if live.status == RUNNING:
                self.pause(live, "server_error")
                if live.conn is not None:
                    live.conn.send(error_message("server_error", "the trial stopped on a server error"))
                    live.conn.close(1011, "server error")

    @staticmethod
    async def _simulated_wait(live: LiveTrial) -> None:
        """The simulated clock's tick (sim_clock.py): the planner's decision about this state and
        the participant's acknowledgement of this state's frame, however long they take."""
        if live.pending is not None:
            await asyncio.wait([live.pending.future])  # not cancelled if this task is (a pause)
        if live.conn is not None:
            await live.replies.wait_for(live.runner.state.tick, live.trial_id)

    async def _still_ours(self, live: LiveTrial) -> bool:
        """Before a frame leaves after a freeze: write (which fences and renews) and see whether
        the lease is still this instance's. False: lost, the trial is dropped here. With the
        database failing the trial plays on from memory (nobody can take it over without the
        database, and every write stays fenced)."""
        if not self.health.ok:
            return True
        try:
            return await self.persist(live, status=None)
        except Exception as exc:
            log.warning("trial %s: confirming its lease failed: %s", live.trial_id, exc)
            return True

    def broadcast(self, live: LiveTrial, *, lateness_ms: float | None) -> None:
        if self.watchers.watched(live.trial_id):
            rate = self.pool.fallbacks.recent_rate
            self.watchers.send(live.trial_id, live.admin_frame(lateness_ms=lateness_ms, fallback_rate=rate))

    # -- the end -------------------------------------------------------------------------------
    async def finish(self, live: LiveTrial, status: str) -> None:
        live.status = status
        live.generation += 1
        if live.grace is not None and asyncio.current_task() is not live.grace:
            live.grace.cancel()
        live.drop_decision()
        live.pauses.end()  # an abandoned trial ends inside its last pause: that pause is part of its record
        extra = {
            "pause_log": list(live.pauses.ended),
            "memory_restored": live.runner.memory_restored,
            "planner_pool_restarts": self.pool.restarts,
        }
        attempt = 0
        while not self.stopping:  # the database may be down for a while: the end waits for it
            attempt += 1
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
                    self.health.succeeded()
                    break
                except LeaseLost:
                    self.lost(live)
                    return
                except Exception as exc:
                    live.put_back(write)
                    self.health.failed(exc)
                    log.warning("trial %s: storing its end failed (attempt %d): %s", live.trial_id, attempt, exc)
            await asyncio.sleep(min(MAX_FLUSH_BACKOFF_S, 0.25 * 2**attempt))
        else:
            # Shutting down with the database gone: the unsaved last ticks are dropped, the
            # participant is told, and the trial resumes from its last stored tick.
            if live.conn is not None:
                live.conn.send(error_message("server_error", "the end of this trial could not be saved"))
                live.conn.close(1011, "server error")
            self.forget(live)
            return
        self.forget(live)
        if live.conn is not None:
            live.conn.send(message)
        self.broadcast(live, lateness_ms=None)
        self.watchers.send(live.trial_id, message)

    def lost(self, live: LiveTrial) -> None:
        """Another instance took this trial over (this one was frozen or cut off past its lease):
        stop it here without writing; its participant is sent to try again (to the new owner)."""
        log.warning("trial %s: lease %d lost to another instance; dropped here", live.trial_id, live.lease.epoch)
        live.generation += 1
        if live.task is not None and not live.task.done() and live.task is not asyncio.current_task():
            live.task.cancel()
        if live.grace is not None and live.grace is not asyncio.current_task():
            live.grace.cancel()
        live.drop_decision()
        if live.conn is not None:
            live.conn.send(error_message("owned_elsewhere", "this trial moved to another server; reconnecting"))
            live.conn.close(CLOSE_RETRY, "owned elsewhere")
        self.forget(live)

    def forget(self, live: LiveTrial) -> None:
        if self.live.get(live.trial_id) is live:
            del self.live[live.trial_id]
        self.on_gone(live.trial_id)

    # -- writes --------------------------------------------------------------------------------
    async def persist(self, live: LiveTrial, *, status: str | None) -> bool:
        """Write this trial's unsaved rows and resume point now (and its status, if given).
        False when its lease was lost (the trial is dropped here); raises on database errors."""
        async with self._write_lock:
            write = live.take_write(status)
            started = time.monotonic()
            try:
                lost = await asyncio.to_thread(self.storage.write, [write])
            except Exception as exc:
                live.put_back(write)
                self.health.failed(exc)
                raise
            self.health.succeeded()
        if lost:
            self.lost(live)
            return False
        if len(self.live) == 1:  # this write renewed the only lease there is
            self.leases_confirmed_at = started
        return True

    async def _flush_forever(self) -> None:
        """Every interval; while the database fails, retries back off (up to 5 s) and the rows
        wait in memory, in order, the trials ticking on."""
        delay = self.flush_interval
        while True:
            await asyncio.sleep(delay)
            try:
                await self.flush()
                delay = self.flush_interval
            except Exception as exc:
                delay = min(MAX_FLUSH_BACKOFF_S, delay * 2)
                log.warning("flushing trial events failed (%s); retrying in %.1fs", exc, delay)

    async def flush(self) -> None:
        """Every live trial's new rows and resume point, and every live trial's lease renewed."""
        async with self._write_lock:
            taken: list[tuple[LiveTrial, Write]] = []
            idle: list[Lease] = []
            for live in self.live.values():
                if live.rows and live.status in (RUNNING, PAUSED):
                    taken.append((live, live.take_write()))
                else:
                    idle.append(live.lease)
            if not taken and not idle:
                self.leases_confirmed_at = time.monotonic()  # no lease to lose
                return
            started = time.monotonic()
            try:
                lost = await asyncio.to_thread(self.storage.write, [w for _, w in taken], renew=idle)
            except Exception as exc:
                for live, write in taken:  # kept for the next try, in order
                    live.put_back(write)
                self.health.failed(exc)
                raise
            self.health.succeeded()
            self.leases_confirmed_at = started
        for trial_id in lost:
            gone = self.live.get(trial_id)
            if gone is not None:
                self.lost(gone)

    async def stop_flusher(self) -> None:
        if self._flusher is not None:
            async with self._write_lock:  # never cancel it in the middle of a write
                self._flusher.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._flusher

    async def stop(self) -> None:
        """Graceful shutdown: running trials pause (resumable after a restart), rows are written."""
        self.stopping = True
        for live in list(self.live.values()):
            if live.status == RUNNING:
                self.pause(live, "server_stop")
            if live.grace is not None:
                live.grace.cancel()
            live.drop_decision()
            if live.conn is not None:
                live.conn.send(error_message("server_restart", "the server is restarting; reconnect to resume"))
                live.conn.close(1012, "server restart")
        await self.stop_flusher()
        for live in list(self.live.values()):
            if live.status == PAUSED:  # (one ending right now is written by its finish)
                with contextlib.suppress(Exception):
                    if await self.persist(live, status=PAUSED):
                        # Free at once: the instance the participant reconnects to takes it.
                        await asyncio.to_thread(self.storage.release, live.lease)
