"""Websockets (docs/architecture.md contract): the participant's game and the admin live view.

    WS /ws/trials/{trial_id}?token=TOKEN         the participant's masked frames, their input
    WS /ws/admin/trials/{trial_id}?token=ADMIN   the full state of a trial, every tick

Close codes (4503 = try again shortly: the trial is run by another instance for now) are in
docs/websocket.md.

Both are thin: the TrialManager on app.state.trials does the work. The token travels in the
query string (browsers cannot set headers on a websocket), so uvicorn's connection log lines
have it redacted (server/log_filters.py).
"""

from __future__ import annotations

from fastapi import APIRouter, WebSocket

from steakhouse.server.game.manager import TrialManager

router = APIRouter(tags=["websockets"])


def _manager(websocket: WebSocket) -> TrialManager:
    return websocket.app.state.trials


@router.websocket("/ws/trials/{trial_id}")
async def participant_socket(websocket: WebSocket, trial_id: str) -> None:
    await _manager(websocket).serve_participant(websocket, trial_id, websocket.query_params.get("token"))


@router.websocket("/ws/admin/trials/{trial_id}")
async def admin_socket(websocket: WebSocket, trial_id: str) -> None:
    await _manager(websocket).serve_admin(websocket, trial_id, websocket.query_params.get("token"))
