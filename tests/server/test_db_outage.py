"""PostgreSQL stopped mid-trial (a server of the test's own, never the shared one): the trial
ticks on from memory, /healthz says degraded, a new entry gets a clear 503, flushes retry with
backoff, and once the database is back every tick is stored.

The outage lasts OUTAGE_S = 12 s rather than the issue's 30 s to keep the suite short: the
behaviour is the same throughout, because after its first failures the flusher's backoff is
at its 5 s cap (0.5, 1, 2, 4, 5 s): 12 s covers the growth to the cap and capped retries; a
longer outage only adds capped retries and rows in memory (STEAKHOUSE_TEST_OUTAGE_S=30 runs the
full one).
"""

from __future__ import annotations

import asyncio
import os
import time
from pathlib import Path

import httpx
import pytest
import sqlalchemy as sa

from tests.server.cluster_player import Played, play, write_study
from tests.utils.server import live_server
from tests.utils.throwaway_pg import postgres_bin, throwaway_postgres

TICK_HZ = 10.0
OUTAGE_S = float(os.environ.get("STEAKHOUSE_TEST_OUTAGE_S", "12"))

pytestmark = pytest.mark.skipif(postgres_bin() is None, reason="needs PostgreSQL's server binaries (initdb)")


@pytest.mark.slow
def test_a_database_outage_mid_trial_loses_no_tick(tmp_path: Path) -> None:
    # Four orders for the robot alone (an idle participant): it plays on through the outage.
    write_study(tmp_path, "outage", int(TICK_HZ * (OUTAGE_S + 20)), layout="island_1")
    with throwaway_postgres() as pg, live_server(pg.url, studies_dir=tmp_path, tick_hz=TICK_HZ) as server:
        record = Played("outage-1")

        async def go() -> dict:
            task = asyncio.create_task(play(server.base_url, "outage", record, timeout=OUTAGE_S + 120, moves=0.0))
            while record.ticks_seen < 2 * TICK_HZ:
                assert not task.done()
                await asyncio.sleep(0.05)
            await asyncio.to_thread(pg.stop)
            stopped, before = time.monotonic(), record.ticks_seen
            seen: dict = {}
            async with httpx.AsyncClient(base_url=server.base_url, timeout=10) as http:
                while time.monotonic() - stopped < OUTAGE_S:
                    health = (await http.get("/healthz")).json()
                    if health["status"] == "degraded" and "health" not in seen:
                        seen["health"] = health
                        entry = await http.post(
                            "/api/studies/outage/participants", json={"external_ids": {"PROLIFIC_PID": "late"}}
                        )
                        seen["entry"] = (entry.status_code, entry.json(), entry.headers.get("retry-after"))
                    await asyncio.sleep(0.25)
                seen["ticked"] = record.ticks_seen - before
                assert record.end is None, "the trial ended during the outage: make it longer"
                await asyncio.to_thread(pg.start)
                while (await http.get("/healthz")).json()["status"] != "ok":
                    await asyncio.sleep(0.2)
            await task
            return seen

        seen = asyncio.run(go())
        assert seen["health"]["database"] == "unreachable"
        status, body, retry_after = seen["entry"]
        assert status == 503 and "database" in body["detail"] and retry_after
        assert seen["ticked"] >= 0.7 * TICK_HZ * OUTAGE_S, seen  # ticking on from memory
        assert len(record.sessions) == 1 and record.end is not None and record.end["status"] == "done"
        engine = sa.create_engine(pg.url)
        try:
            with engine.connect() as conn:
                ticks = [r.tick for r in conn.execute(sa.text("SELECT tick FROM events ORDER BY tick"))]
                ((trial_status, last_tick),) = conn.execute(sa.text("SELECT status, last_tick FROM trials"))
        finally:
            engine.dispose()
        assert ticks == list(range(record.end["tick"])) and last_tick == record.end["tick"]
        assert trial_status == "done"
        assert "database reachable again" in server.log_text()
