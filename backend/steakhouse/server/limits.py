"""Request body limits per route class, enforced before the app reads (let alone parses) a body.

Without them a 10 MB JSON body to the public entry route was read and parsed on the event loop
for seconds, and every live trial stopped ticking meanwhile. Limits (Settings, bytes):

    PUT /api/admin/studies/{slug}   upload_limit_bytes  (default 1 MiB: a study config)
    everything else                 body_limit_bytes    (default 16 KiB: entry, consent,
                                                         questionnaire answers, exclusions)

A declared `Content-Length` over the limit is answered 413 at once, on the headers, without
waiting for the body (a `Content-Length: 1000000000` with 19 bytes sent gets its 413 at once);
a body without one (chunked) is counted as it streams and cut off with 413 as soon as it passes
the limit. A 413 closes the connection, but not at once: a client that is still sending its
body when the server closes gets a reset instead of the answer (httpx's AsyncClient did, posting
4 MB), so after the 413 is written the rest of the body is read and dropped, as nginx's
lingering close does, for at most DRAIN_S seconds and DRAIN_BYTES bytes; then the connection
closes. A body beyond that bound still gets a reset.
"""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass

from starlette.types import ASGIApp, Message, Receive, Scope, Send


@dataclass(frozen=True, slots=True)
class RouteLimit:
    """`limit` bytes for requests with this method whose path matches `path` (a regex)."""

    method: str
    path: re.Pattern[str]
    limit: int


def route_limits(*, body_limit: int, upload_limit: int) -> tuple[int, list[RouteLimit]]:
    """The app's route classes: (the default limit, the routes that differ from it)."""
    return body_limit, [RouteLimit("PUT", re.compile(r"^/api/admin/studies/[^/]+$"), upload_limit)]


class _BodyTooLarge(Exception):
    """Raised from `receive` once the body passes its limit: the app stops reading."""


def _declared_length(scope: Scope) -> int | None:
    for name, value in scope["headers"]:
        if name == b"content-length":
            try:
                return int(value)
            except ValueError:  # the HTTP parser refuses these first; count the bytes then
                return None
    return None


DRAIN_S = 2.0
DRAIN_BYTES = 16 * 1024 * 1024


async def _drain(receive: Receive) -> int:
    """Reads and drops what is left of the body, within the bounds; the bytes dropped."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + DRAIN_S
    drained = 0
    while drained < DRAIN_BYTES:
        try:
            message = await asyncio.wait_for(receive(), max(0.0, deadline - loop.time()))
        except TimeoutError:
            break
        if message["type"] != "http.request":  # the client went away
            break
        drained += len(message.get("body", b""))
        if not message.get("more_body", False):
            break
    return drained


async def _send_413(receive: Receive, send: Send, limit: int) -> None:
    body = json.dumps({"detail": f"request body too large: this route takes at most {limit} bytes"}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": 413,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
                # The server drops the connection once the rest of the body is drained.
                (b"connection", b"close"),
            ],
        }
    )
    # The whole answer goes out now; the response ends (and the server closes) after the drain.
    await send({"type": "http.response.body", "body": body, "more_body": True})
    await _drain(receive)
    await send({"type": "http.response.body", "body": b""})


class BodyLimitMiddleware:
    """ASGI middleware: 413 for request bodies over their route's limit (see the module doc)."""

    def __init__(self, app: ASGIApp, *, default_limit: int, routes: Sequence[RouteLimit] = ()) -> None:
        self.app = app
        self.default_limit = default_limit
        self.routes = tuple(routes)

    def limit_for(self, method: str, path: str) -> int:
        for route in self.routes:
            if route.method == method and route.path.match(path):
                return route.limit
        return self.default_limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.limit_for(scope["method"], scope["path"])
        declared = _declared_length(scope)
        if declared is not None and declared > limit:
            await _send_413(receive, send, limit)
            return

        received = 0
        exceeded = False
        started = False

        async def counted_receive() -> Message:
            nonlocal received, exceeded
            if exceeded:
                raise _BodyTooLarge
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    exceeded = True
                    raise _BodyTooLarge
            return message

        async def guarded_send(message: Message) -> None:
            nonlocal started
            if exceeded:  # the app's answer to the broken-off read (FastAPI: a 400) is replaced
                return
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, counted_receive, guarded_send)
        except Exception:
            # Whatever the app made of the broken-off read (_BodyTooLarge or its own error) is
            # this request's 413; any other failure is the app's.
            if not exceeded:
                raise
        if exceeded and not started:
            await _send_413(receive, send, limit)
