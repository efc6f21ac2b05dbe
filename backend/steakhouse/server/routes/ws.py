"""Websockets (DESIGN.md contract): the participant's game and the admin live view.

    WS /ws/trials/{trial_id}?token=TOKEN         the participant's masked frames, their input
    WS /ws/admin/trials/{trial_id}?token=ADMIN   the full state of a trial, every tick

Close codes (4503 = try again shortly: the trial is run by another instance for now) are in
docs/websocket.md.

Both are thin: the TrialManager on app.state.trials does the work. The token travels in the
query string (browsers cannot set headers on a websocket), so uvicorn's connection log lines
have it redacted.
"""

from __future__ import annotations

import logging
import re

from fastapi import APIRouter, WebSocket

from steakhouse.server.game.manager import TrialManager

router = APIRouter(tags=["websockets"])

_TOKEN = re.compile(r"(token=)[^&\s\"]+")


class RedactTokens(logging.Filter):
    """Replaces `token=<secret>` in log records with `token=***`."""

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.args, tuple) and any(isinstance(a, str) and "token=" in a for a in record.args):
            record.args = tuple(_TOKEN.sub(r"\1***", a) if isinstance(a, str) else a for a in record.args)
        elif isinstance(record.msg, str) and "token=" in record.msg:
            record.msg = _TOKEN.sub(r"\1***", record.msg)
        return True


for _name in ("uvicorn.error", "uvicorn.access"):
    if not any(isinstance(f, RedactTokens) for f in logging.getLogger(_name).filters):
        logging.getLogger(_name).addFilter(RedactTokens())


def _manager(websocket: WebSocket) -> TrialManager:
    return websocket.app.state.trials


@router.websocket("/ws/trials/{trial_id}")
async def participant_socket(websocket: WebSocket, trial_id: str) -> None:
    await _manager(websocket).serve_participant(websocket, trial_id, websocket.query_params.get("token"))


@router.websocket("/ws/admin/trials/{trial_id}")
async def admin_socket(websocket: WebSocket, trial_id: str) -> None:
    await _manager(websocket).serve_admin(websocket, trial_id, websocket.query_params.get("token"))
