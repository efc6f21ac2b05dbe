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

from steakhouse.server.game.live import LiveTrial
from steakhouse.server.game.messages import error_message
from steakhouse.server.game.planner_pool import PlannerPool
from steakhouse.server.game.storage import TrialStorage, Write
from steakhouse.server.game.transport import Watchers
from steakhouse.store import trials as trial_store

log = logging.getLogger(__name__)

RUNNING, PAUSED, DONE, ABANDONED = trial_store.RUNNING, trial_store.PAUSED, trial_store.DONE, trial_store.ABANDONED
FLUSH_INTERVAL_S = 0.5
FINISH_ATTEMPTS = 5


def _phase(trial_id: str) -> float:
    """A fixed fraction of a period, in [0, 1), by trial: trials that start together (a lab
    session, a benchmark) would otherwise tick at the same instants, and the last one of each
    burst would run late by the others' work."""
    return (zlib.crc32(trial_id.encode()) % 64) / 64.0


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
        self.stopping = False
        self._write_lock = asyncio.Lock()
        self._flusher: asyncio.Task[None] | None = None

    def start(self) -> None:
        self._flusher = asyncio.create_task(self._flush_forever(), name="trial-flusher")

    # -- running and pausing -------------------------------------------------------------------
    async def resume(self, live: LiveTrial) -> None:
        now = time.monotonic()
        live.end_pause(now)
        live.status = RUNNING
        await self.persist(live, status=RUNNING)
        if live.over:  # ended (time limit) while the participant was away
            await self.finish(live, DONE)
            return
        live.next_at = now + live.period * (1.0 + _phase(live.trial_id))
        # Always a fresh request: one made before the pause may have run out of time meanwhile.
        live.request_decision(self.pool, deadline=live.next_at - live.margin)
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
        await self.persist(live, status=PAUSED)
        live.grace = asyncio.create_task(self._grace(live))

    def reconnected(self, live: LiveTrial) -> None:
        if live.grace is not None:
            live.grace.cancel()
            live.grace = None

    async def _grace(self, live: LiveTrial) -> None:
        await asyncio.sleep(live.runtime.disconnect_grace_s)
        if live.status == PAUSED and live.conn is None:
            log.info("trial %s abandoned after %.0fs without the participant", live.trial_id, live.runtime.disconnect_grace_s)
            await self.finish(live, ABANDONED)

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
                self.broadcast(live, lateness_ms=lateness_ms)
                if live.over:
                    await self.finish(live, DONE)
                    return
                live.next_at += live.period
                if live.next_at < time.monotonic():  # behind schedule: never burst to catch up
                    live.next_at = time.monotonic()
        except asyncio.CancelledError:
            raise
        except Exception:
            log.exception("trial %s: tick loop failed; the trial is paused", live.trial_id)
            if live.status == RUNNING:
                self.pause(live, "server_error")
                if live.conn is not None:
                    live.conn.send(error_message("server_error", "the trial stopped on a server error"))
                    live.conn.close(1011, "server error")

    def broadcast(self, live: LiveTrial, *, lateness_ms: float | None) -> None:
        if self.watchers.watched(live.trial_id):
            self.watchers.send(live.trial_id, live.admin_frame(lateness_ms=lateness_ms))

    # -- the end -------------------------------------------------------------------------------
    async def finish(self, live: LiveTrial, status: str) -> None:
        live.status = status
        live.generation += 1
        if live.grace is not None and asyncio.current_task() is not live.grace:
            live.grace.cancel()
        live.drop_decision()
        extra = {
            "pause_log": list(live.pauses.ended),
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
            self.forget(live)
            return
        self.forget(live)
        if live.conn is not None:
            live.conn.send(message)
        self.broadcast(live, lateness_ms=None)
        self.watchers.send(live.trial_id, message)

    def forget(self, live: LiveTrial) -> None:
        if self.live.get(live.trial_id) is live:
            del self.live[live.trial_id]
        self.on_gone(live.trial_id)

    # -- writes --------------------------------------------------------------------------------
    async def persist(self, live: LiveTrial, *, status: str | None) -> None:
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
                    await self.persist(live, status=PAUSED)
