"""Helpers for driving the participant API in tests (entry, auth headers, blinding check)."""

from __future__ import annotations

from typing import Any

import httpx

# The participant must never learn a trial's planner: no planner name or the word itself.
BLINDED_WORDS: tuple[str, ...] = ("planner", "fov_aware", "baseline", "greedy")


def bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


def enter(http: httpx.Client, slug: str, **external_ids: str) -> dict[str, Any]:
    response = http.post(f"/api/studies/{slug}/participants", json={"external_ids": external_ids})
    assert response.status_code == 201, response.text
    return response.json()


def assert_blind(response: httpx.Response) -> None:
    """Fails if the response text mentions any planner (checked on the raw JSON text)."""
    text = response.text.lower()
    leaked = [word for word in BLINDED_WORDS if word in text]
    assert not leaked, f"participant response leaks {leaked}: {response.text[:500]}"


def finish_trial_in_db(database_url: str, trial_id: str, *, status: str = "done") -> None:
    """End a trial the way the game loop does (store.trials.finish_trial), from the test side."""
    from steakhouse.store import trials
    from steakhouse.store.db import Database

    db = Database(database_url)
    try:
        with db.session() as session:
            trials.update_trial_progress(session, trial_id=trial_id, status="running", last_tick=0)
            trials.append_events(session, trial_id=trial_id, rows=[{"tick": t, "payload": {"t": t}} for t in range(3)])
            trials.finish_trial(session, trial_id=trial_id, status=status, metrics={"timesteps": 3})
            session.commit()
    finally:
        db.dispose()
