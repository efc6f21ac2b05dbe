"""The browser and connection check before consent (no token yet: it comes with a pass).

    WS   /ws/check                    echoes pings, so the page can time round trips
    POST /api/studies/{slug}/checks   the measured figures -> passed (with the enrolment) or
                                      failed (why, how to fix it; screened out, no order taken)

The check socket needs no trial and no token; it answers at most MAX_PINGS pings within
IDLE_S of each other, then closes, so an idle or hostile client cannot hold it open.
"""

from __future__ import annotations

import asyncio
import contextlib
import json

from fastapi import APIRouter, Depends, Header, HTTPException, WebSocket, WebSocketDisconnect, status

from steakhouse.server.deps import SessionDep, StateDep, limit_entries
from steakhouse.server.errors import problem, unprocessable
from steakhouse.server.routes.participants import entry_public
from steakhouse.server.schemas.errors import error_responses
from steakhouse.server.schemas.participant import CheckCreate, CheckFailurePublic, CheckResultPublic
from steakhouse.server.services.enrollment import MissingIdentity, StudyNotFound
from steakhouse.server.services.screening import run_check

router = APIRouter(tags=["participants"])

MAX_PINGS = 40
IDLE_S = 10.0
MAX_MESSAGE_CHARS = 200


# A passed check enrols the participant: the same rate limit as the entry route.
@router.post(
    "/api/studies/{slug}/checks",
    response_model=CheckResultPublic,
    responses=error_responses(400, 404, 413, 422, 429),
    dependencies=[Depends(limit_entries)],
)
def post_check(
    slug: str,
    body: CheckCreate,
    session: SessionDep,
    state: StateDep,
    user_agent: str | None = Header(default=None),
) -> CheckResultPublic:
    """Judge the browser's figures. Passed: `entry` holds the enrolment, as the entry route
    gives it. Failed: `reasons`; the participant is recorded as screened out and may retry."""
    try:
        result = run_check(session, slug=slug, body=body, user_agent=user_agent, planner_names=state.planner_names)
    except StudyNotFound:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no study {slug!r}") from None
    except MissingIdentity as exc:  # the schema requires one already; enrolment checks again
        raise unprocessable([problem(["body", "external_ids"], str(exc), "missing_identity")]) from None
    return CheckResultPublic(
        passed=result.passed,
        reasons=[CheckFailurePublic(code=f.code, message=f.message, fix=f.fix) for f in result.failures],
        rtt_ms=result.figures.rtt_median_ms,
        window_width=result.figures.window_width,
        window_height=result.figures.window_height,
        ua_family=result.ua_family,
        entry=entry_public(result.entry) if result.entry else None,
    )


def _pong(raw: str) -> dict[str, object]:
    """The answer to one message: a pong carrying the ping's `seq`, or an error."""
    if len(raw) > MAX_MESSAGE_CHARS:
        return {
            "type": "error",
            "code": "too_long",
            "message": f"messages here are at most {MAX_MESSAGE_CHARS} characters",
        }
    try:
        msg = json.loads(raw)
    except ValueError:
        return {"type": "error", "code": "bad_json", "message": "not JSON"}
    if not isinstance(msg, dict) or msg.get("type") != "ping":
        return {"type": "error", "code": "bad_type", "message": 'only {"type": "ping", "seq": n} is understood here'}
    seq = msg.get("seq")
    return {"type": "pong", "seq": seq if isinstance(seq, int) and not isinstance(seq, bool) else None}


@router.websocket("/ws/check")
async def check_socket(websocket: WebSocket) -> None:
    await websocket.accept()
    try:
        for _ in range(MAX_PINGS):
            message = await asyncio.wait_for(websocket.receive(), timeout=IDLE_S)
            if message["type"] == "websocket.disconnect":
                return
            text = message.get("text")
            reply = _pong(text) if text is not None else {"type": "error", "code": "binary", "message": "send text"}
            await websocket.send_text(json.dumps(reply))
        await websocket.close(1000, "enough pings")
    except (TimeoutError, WebSocketDisconnect):
        with contextlib.suppress(RuntimeError):  # already closed by the client
            await websocket.close(1000, "idle")
