"""A game websocket's transport: accept, the one receive loop, refusals, the admin watchers.

Both sockets, the participant's and the admin live view's, go through `accepted` and
`receive_loop`: one place reads a frame, applies the rate limit, parses it and answers a refused
message with an `error`. What a message means is the caller's `handle` (the lifecycle's input
for a participant, "read only" for the admin view). Every accepted socket gets a sequence
number from one counter for the process, so the newest of two sockets for a trial is known
whatever order their token checks finish in.
"""

from __future__ import annotations

import itertools
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

from starlette.websockets import WebSocket

from steakhouse.server.game.connection import Connection
from steakhouse.server.game.messages import (
    AnyMessage,
    MessageError,
    PingMessage,
    error_message,
    parse_client_message,
)

ClientMessage = AnyMessage
Handler = Callable[[ClientMessage], None]

_accepted = itertools.count(1)


@asynccontextmanager
async def accepted(websocket: WebSocket) -> AsyncIterator[Connection]:
    """Accept the socket; its Connection (with its sequence number) until the block ends."""
    await websocket.accept()
    conn = Connection(websocket, seq=next(_accepted))
    conn.start()
    try:
        yield conn
    finally:
        conn.close()
        await conn.wait_closed(timeout=1.0)
        conn.cancel()


async def refuse(conn: Connection, code: str, message: str, close_code: int) -> None:
    """Tell the client why (an `error`), then close with `close_code`."""
    conn.send(error_message(code, message))
    conn.close(close_code, code)
    await conn.wait_closed()


async def receive_loop(websocket: WebSocket, conn: Connection, handle: Handler) -> None:
    """Until the client goes: rate limit, parse, `handle`; a MessageError is answered."""
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return
        if not conn.limiter.allow():
            conn.send(error_message("rate_limited", "too many messages; slow down"))
            continue
        text = message.get("text")
        try:
            handle(parse_client_message(text if text is not None else message.get("bytes")))
        except MessageError as exc:
            conn.send(error_message(exc.code, exc.message))


def read_only(message: ClientMessage) -> None:
    """The admin live view's handler: it only watches (pings are fine)."""
    if not isinstance(message, PingMessage):
        raise MessageError("read_only", "the admin live view only watches")


class Watchers:
    """The admin live-view sockets of each trial."""

    def __init__(self) -> None:
        self._by_trial: dict[str, set[Connection]] = {}

    def add(self, trial_id: str, conn: Connection) -> None:
        self._by_trial.setdefault(trial_id, set()).add(conn)

    def remove(self, trial_id: str, conn: Connection) -> None:
        watchers = self._by_trial.get(trial_id)
        if watchers is not None:
            watchers.discard(conn)
            if not watchers:
                del self._by_trial[trial_id]

    def watched(self, trial_id: str) -> bool:
        return bool(self._by_trial.get(trial_id))

    def send(self, trial_id: str, message: dict[str, Any]) -> None:
        for conn in self._by_trial.get(trial_id, ()):
            conn.send(message)

    def close_all(self, code: int, reason: str) -> None:
        for watchers in self._by_trial.values():
            for conn in watchers:
                conn.close(code, reason)
