"""The request guards on their own: body limit middleware (over a tiny ASGI app), the entry
rate limiter (with a fake clock), the log filters."""

from __future__ import annotations

import asyncio
import json
import logging
import re

import pytest
from starlette.types import Message, Receive, Scope, Send
from steakhouse.server.limits import BodyLimitMiddleware, RouteLimit
from steakhouse.server.log_filters import OneLineInvalidUtf8, RedactTokens
from steakhouse.server.ratelimit import RateLimiter, retry_after_header


async def _reading_app(scope: Scope, receive: Receive, send: Send) -> None:
    """Reads the whole body like a framework does; a failed read becomes its own 400."""
    body = b""
    try:
        while True:
            message = await receive()
            body += message.get("body", b"")
            if not message.get("more_body"):
                break
    except Exception:
        await send({"type": "http.response.start", "status": 400, "headers": []})
        await send({"type": "http.response.body", "body": b"framework error"})
        return
    await send({"type": "http.response.start", "status": 200, "headers": []})
    await send({"type": "http.response.body", "body": str(len(body)).encode()})


def _call(path: str, chunks: list[bytes], *, declared: int | None = None, method: str = "POST") -> tuple[int, bytes]:
    middleware = BodyLimitMiddleware(
        _reading_app, default_limit=100, routes=[RouteLimit("PUT", re.compile(r"^/upload$"), 1000)]
    )
    headers = [(b"content-length", str(declared).encode())] if declared is not None else []
    scope = {"type": "http", "method": method, "path": path, "headers": headers}
    pending = [{"type": "http.request", "body": c, "more_body": i < len(chunks) - 1} for i, c in enumerate(chunks)]
    reads = 0
    reads_before_answer: int | None = None
    sent: list[Message] = []

    async def receive() -> Message:
        nonlocal reads
        reads += 1
        return pending.pop(0) if pending else {"type": "http.disconnect"}

    async def send(message: Message) -> None:
        nonlocal reads_before_answer
        if message["type"] == "http.response.start":
            reads_before_answer = reads
        sent.append(message)

    asyncio.run(middleware(scope, receive, send))
    status = sent[0]["status"]
    if status == 413:
        assert (b"connection", b"close") in sent[0]["headers"]
        # The whole answer is out before the rest of the body is drained (then the response ends).
        assert sent[1]["more_body"] is True and sent[-1] == {"type": "http.response.body", "body": b""}
        assert not pending, "the rest of the body was drained"
    return status, b"".join(m.get("body", b"") for m in sent[1:]) + f"|reads={reads_before_answer}".encode()


def test_declared_length_over_the_limit_is_refused_before_any_read() -> None:
    status, body = _call("/x", [b"{}"], declared=101)
    assert status == 413 and body.endswith(b"|reads=0")
    assert json.loads(body.split(b"|")[0])["detail"].endswith("at most 100 bytes")


def test_streamed_body_is_cut_off_once_over_the_limit() -> None:
    status, body = _call("/x", [b"a" * 60, b"b" * 60, b"c" * 60])
    assert status == 413 and body.endswith(b"|reads=2")  # the framework's 400 was replaced


def test_bodies_within_their_route_limit_pass() -> None:
    assert _call("/x", [b"a" * 50, b"b" * 50]) == (200, b"100|reads=2")
    assert _call("/upload", [b"a" * 900], method="PUT", declared=900) == (200, b"900|reads=1")
    assert _call("/upload", [b"a" * 900], method="POST")[0] == 413  # the class is per method too


def test_token_bucket_per_key() -> None:
    now = [0.0]
    limiter = RateLimiter(rate=2.0, burst=3, clock=lambda: now[0])
    assert [limiter.take("a") for _ in range(3)] == [0.0, 0.0, 0.0]
    assert limiter.take("a") == pytest.approx(0.5)
    assert limiter.take("b") == 0.0  # another address has its own bucket
    now[0] = 0.5
    assert limiter.take("a") == 0.0 and limiter.take("a") > 0
    assert retry_after_header(0.01) == "1" and retry_after_header(2.2) == "3"


def test_token_bucket_forgets_refilled_and_excess_keys() -> None:
    now = [0.0]
    limiter = RateLimiter(rate=1.0, burst=2, max_keys=3, clock=lambda: now[0])
    for key in "abcde":
        limiter.take(key)
    assert len(limiter) == 3  # the oldest went first
    now[0] = 10.0  # every bucket has refilled: as good as new, nothing to keep
    limiter.take("z")
    assert len(limiter) == 1
    with pytest.raises(ValueError):
        RateLimiter(rate=0, burst=1)


def _record(msg: str, args: tuple[object, ...] = (), exc: bool = False) -> logging.LogRecord:
    exc_info = None
    if exc:
        try:
            b"\xff".decode()
        except UnicodeDecodeError as error:
            exc_info = (type(error), error, error.__traceback__)
    return logging.LogRecord("uvicorn.error", logging.ERROR, __file__, 1, msg, args, exc_info)


def test_invalid_utf8_is_one_warning_line() -> None:
    record = _record("Invalid UTF-8 sequence received from client.", exc=True)
    assert OneLineInvalidUtf8().filter(record)
    formatted = logging.Formatter("%(levelname)s %(message)s").format(record)
    assert formatted == "WARNING websocket closed (1007): invalid UTF-8 in a text frame from the client"
    other = _record("something else", exc=True)
    OneLineInvalidUtf8().filter(other)
    assert other.exc_info is not None and other.levelname == "ERROR"


def test_tokens_are_redacted() -> None:
    record = _record('%s - "WebSocket %s" [accepted]', ("127.0.0.1:1", "/ws/trials/t_1?token=SECRET&x=1"))
    RedactTokens().filter(record)
    assert "SECRET" not in record.getMessage() and "token=***&x=1" in record.getMessage()
