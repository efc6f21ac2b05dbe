"""One websocket's outgoing side and its input rate limit.

The tick loop never awaits a client: messages go into an outbox drained by a sender task. A
slow client cannot make the outbox grow without bound: a new frame replaces a frame still
waiting (frames are full snapshots, the newest is all that matters), and `error` replies beyond
a small backlog are dropped. Order is kept, so `trial_end` always follows the last frame.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections import deque
from typing import Any

from starlette.websockets import WebSocket, WebSocketState

from steakhouse import json_text

log = logging.getLogger(__name__)

MAX_PENDING_ERRORS = 32

# Close codes (4000-4999 are for applications).
CLOSE_REPLACED = 4000
CLOSE_UNAUTHORIZED = 4401
CLOSE_FORBIDDEN = 4403
CLOSE_NOT_FOUND = 4404
CLOSE_CONFLICT = 4409
# Try again shortly (with backoff), the same URL: another instance owns this trial right now, or
# the database is unreachable. A client reconnects on this one; on the others it gives up.
CLOSE_RETRY = 4503


class RateLimiter:
    """Token bucket: `rate` messages a second on average, bursts up to `burst`."""

    def __init__(self, rate: float = 30.0, burst: float = 60.0) -> None:
        self.rate, self.burst = rate, burst
        self._tokens, self._last = burst, time.monotonic()

    def allow(self) -> bool:
        now = time.monotonic()
        self._tokens = min(self.burst, self._tokens + (now - self._last) * self.rate)
        self._last = now
        if self._tokens >= 1.0:
            self._tokens -= 1.0
            return True
        return False


class Connection:
    def __init__(self, websocket: WebSocket, *, seq: int = 0) -> None:
        self.websocket = websocket
        self.seq = seq  # order of acceptance in this process (transport.accepted): newer is larger
        self.limiter = RateLimiter()
        self._outbox: deque[tuple[str, str]] = deque()  # (kind, text)
        self._wake = asyncio.Event()
        self._closing: tuple[int, str] | None = None
        self._sender: asyncio.Task[None] | None = None
        self.dropped_frames = 0
        self.dropped_errors = 0

    def start(self) -> None:
        self._sender = asyncio.create_task(self._run(), name="ws-sender")

    @property
    def open(self) -> bool:
        return self._closing is None and self.websocket.application_state == WebSocketState.CONNECTED

    def send(self, message: dict[str, Any]) -> None:
        """Queue a message (never blocks)."""
        if self._closing is not None:
            return
        kind = str(message.get("type"))
        text = json_text.dumps(message)
        if kind in ("frame", "admin_frame"):
            for i in range(len(self._outbox) - 1, -1, -1):
                if self._outbox[i][0] == kind:
                    self._outbox[i] = (kind, text)  # same place in the order: the old frame's
                    self.dropped_frames += 1
                    self._wake.set()
                    return
        elif kind == "error" and sum(1 for k, _ in self._outbox if k == "error") >= MAX_PENDING_ERRORS:
            self.dropped_errors += 1
            return
        self._outbox.append((kind, text))
        self._wake.set()

    def close(self, code: int = 1000, reason: str = "") -> None:
        """Send what is queued, then close with `code` and `reason`."""
        if self._closing is None:
            self._closing = (code, reason[:120])
            self._wake.set()

    async def _run(self) -> None:
        ws = self.websocket
        try:
            while True:
                while self._outbox:
                    _, text = self._outbox.popleft()
                    await ws.send_text(text)
                if self._closing is not None:
                    code, reason = self._closing
                    with contextlib.suppress(Exception):
                        await ws.close(code=code, reason=reason)
                    return
                self._wake.clear()
                await self._wake.wait()
        except Exception as exc:  # the client went away mid-send: the receive loop notices
            log.debug("websocket send stopped: %s", exc)

    async def wait_closed(self, timeout: float = 5.0) -> None:
        if self._sender is not None:
            with contextlib.suppress(asyncio.TimeoutError, asyncio.CancelledError):
                await asyncio.wait_for(asyncio.shield(self._sender), timeout)

    def cancel(self) -> None:
        if self._sender is not None and not self._sender.done():
            self._sender.cancel()
