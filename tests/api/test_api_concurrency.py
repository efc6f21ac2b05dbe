"""Counterbalancing under concurrent sign-ups, and the abandonment timeout.

The race to prevent: two simultaneous entries both count the same fill, both see the same
order as emptiest and both take it. Requests here are released together by a barrier, many
times over, on PostgreSQL (real row locks, a real connection pool) and SQLite.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from datetime import timedelta
from typing import Any

import httpx
from sqlalchemy import update
from steakhouse.store.db import Database
from steakhouse.store.models import Participant
from steakhouse.store.types import utcnow

from tests.utils.participants import enter
from tests.utils.server import LiveServer, live_server


def counted(http: httpx.Client, live: LiveServer, slug: str = "paper_2x2") -> list[int]:
    body = http.get(f"/api/admin/studies/{slug}/counterbalance", headers=live.admin_headers)
    return [o["counted"] for o in body.json()["orders"]]


def simultaneous_entries(live: LiveServer, names: list[str]) -> list[dict[str, Any]]:
    """Each name enters from its own client and connection, all released at one instant."""
    barrier = threading.Barrier(len(names))

    def one(name: str) -> dict[str, Any]:
        with live.client() as http:
            http.get("/healthz")  # connect before the barrier, so the posts start together
            barrier.wait()
            response = http.post(
                "/api/studies/paper_2x2/participants",
                json={"external_ids": {"participant": name}},
            )
            assert response.status_code == 201, response.text
            return response.json()

    with ThreadPoolExecutor(max_workers=len(names)) as pool:
        return list(pool.map(one, names))


def test_parallel_signups_on_postgres_never_double_take_the_last_slot(
    postgres_db_url: str,
) -> None:
    with live_server(postgres_db_url) as live, live.client() as http:
        # Three orders hold one participant each: order 3 has the last free slot of the round.
        for name in ("a", "b", "c"):
            enter(http, "paper_2x2", participant=name)
        assert counted(http, live) == [1, 1, 1, 0]
        total = 3
        for round_no in range(6):
            names = [f"r{round_no}-{k}" for k in range(9)]
            entries = simultaneous_entries(live, names)
            assert len({e["participant_id"] for e in entries}) == len(names)
            total += len(names)
            counts = counted(http, live)
            # Entries serialised by the study lock fill the emptiest order first, so the spread
            # never exceeds one; without the lock, entries read the same fill and pile onto one
            # order (measured: [5, 1, 1, 5] after the first round).
            assert sum(counts) == total
            assert max(counts) - min(counts) <= 1, (round_no, counts)


def test_parallel_signups_on_both_databases_stay_balanced(live: LiveServer) -> None:
    with live.client() as http:
        entries = simultaneous_entries(live, [f"n{k}" for k in range(16)])
        assert len({e["participant_id"] for e in entries}) == 16
        assert counted(http, live) == [4, 4, 4, 4]


def test_simultaneous_entries_with_one_id_make_one_participant(live: LiveServer) -> None:
    barrier = threading.Barrier(8)

    def one(_: int) -> str:
        with live.client() as http:
            http.get("/healthz")
            barrier.wait()
            response = http.post(
                "/api/studies/paper_2x2/participants",
                json={"external_ids": {"PROLIFIC_PID": "twin"}},
            )
            assert response.status_code == 201, response.text
            return response.json()["participant_id"]

    with ThreadPoolExecutor(max_workers=8) as pool:
        ids = set(pool.map(one, range(8)))
    assert len(ids) == 1
    with live.client() as http:
        assert sum(counted(http, live)) == 1


def test_abandoned_sessions_time_out_and_free_their_order(live: LiveServer) -> None:
    with live.client() as http:
        first = enter(http, "paper_2x2", participant="gone")
        assert counted(http, live) == [1, 0, 0, 0]
        # The session has been idle past the study's timeout (60 min): back-date its activity.
        db = Database(live.database_url)
        try:
            with db.session() as session:
                session.execute(
                    update(Participant)
                    .where(Participant.id == first["participant_id"])
                    .values(last_active_at=utcnow() - timedelta(minutes=61))
                )
                session.commit()
        finally:
            db.dispose()
        body = http.get("/api/admin/studies/paper_2x2/counterbalance", headers=live.admin_headers).json()
        assert body["orders"][0]["abandoned"] == 1 and body["orders"][0]["counted"] == 0
        nxt = enter(http, "paper_2x2", participant="next")
        rows = http.get("/api/admin/studies/paper_2x2/participants", headers=live.admin_headers).json()
        status = {r["participant_id"]: (r["status"], r["order_index"]) for r in rows}
        assert status[first["participant_id"]] == ("abandoned", 0)
        assert status[nxt["participant_id"]] == ("consent_pending", 0)
        # Coming back revives the session, and it holds its slot again.
        enter(http, "paper_2x2", participant="gone")
        assert counted(http, live) == [2, 0, 0, 0]
