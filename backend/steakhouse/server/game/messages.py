"""Client -> server websocket messages (docs/architecture.md contract), validated with pydantic.

    {"type": "subtask", "name": <subtask name>}
    {"type": "interrupt", "action": "up" | "down" | "left" | "right" | "stay" | "interact"}
    {"type": "ping"}       (optionally "tick": N, see below)
    {"type": "ready"}      the participant pressed Start on the ready step (docs/websocket.md)

A ping with a `tick` says "I have taken in the frame of tick N and sent all I answer to it" (a
model participant on a pilot's simulated clock, server/game/sim_clock.py, sends it after each
frame; the tick loop there waits for it). Elsewhere the tick is ignored.

`parse_client_message` turns raw text into one of the models or raises `MessageError` with a
stable `code` the server sends back in an `error` message. Nothing here touches a trial.
"""

from __future__ import annotations

import json
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from steakhouse.domain.state import ACTIONS
from steakhouse.domain.subtasks import SUBTASK_NAMES

# A real message is under 100 bytes; anything near this is garbage or an attack.
MAX_MESSAGE_BYTES = 4096
ACTION_LABELS: tuple[str, ...] = tuple(a.label for a in ACTIONS)
MESSAGE_TYPES: tuple[str, ...] = ("subtask", "interrupt", "ping", "ready")


class MessageError(Exception):
    """A message the server refuses; `code` is machine-readable, `message` is for people."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SubtaskMessage(_Message):
    type: Literal["subtask"]
    name: str = Field(max_length=64)


class InterruptMessage(_Message):
    type: Literal["interrupt"]
    action: str = Field(max_length=16)


class PingMessage(_Message):
    type: Literal["ping"]
    tick: int | None = Field(default=None, ge=0, le=10**9)


class ReadyMessage(_Message):
    type: Literal["ready"]


AnyMessage = SubtaskMessage | InterruptMessage | PingMessage | ReadyMessage
ClientMessage = Annotated[AnyMessage, Field(discriminator="type")]
_ADAPTER: TypeAdapter[AnyMessage] = TypeAdapter(ClientMessage)


def parse_client_message(raw: str | bytes | None) -> AnyMessage:
    """Validate one websocket message; raises MessageError (code, message) when it is refused."""
    if raw is None or isinstance(raw, bytes):
        raise MessageError("malformed", "messages must be JSON text, not binary")
    size = len(raw.encode("utf-8", errors="replace"))
    if size > MAX_MESSAGE_BYTES:
        raise MessageError("too_large", f"message of {size} bytes; the limit is {MAX_MESSAGE_BYTES}")
    try:
        data: Any = json.loads(raw)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise MessageError("malformed", f"not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise MessageError("malformed", "a message must be a JSON object with a 'type'")
    kind = data.get("type")
    if kind not in MESSAGE_TYPES:
        raise MessageError("unknown_type", f"unknown message type {kind!r}; one of {', '.join(MESSAGE_TYPES)}")
    try:
        message = _ADAPTER.validate_python(data)
    except ValidationError as exc:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc'][1:]) or 'message'}: {e['msg']}" for e in exc.errors())
        raise MessageError("invalid_message", f"invalid {kind} message: {problems}") from None
    if isinstance(message, SubtaskMessage) and message.name not in SUBTASK_NAMES:
        raise MessageError("unknown_subtask", f"unknown subtask {message.name!r}; one of {', '.join(SUBTASK_NAMES)}")
    if isinstance(message, InterruptMessage) and message.action not in ACTION_LABELS:
        raise MessageError(
            "unknown_action", f"unknown interrupt action {message.action!r}; one of {', '.join(ACTION_LABELS)}"
        )
    return message


def error_message(code: str, message: str, **extra: Any) -> dict[str, Any]:
    """The server's `error` message (docs/architecture.md: `code`, `message`)."""
    return {"type": "error", "code": code, "message": message, **extra}
