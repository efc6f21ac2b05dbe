"""Several instances on one PostgreSQL, with real processes on loopback (issue 13).

- SQLite refuses a second instance on the same file.
- A frozen owner (SIGSTOP past its lease) cannot write over the instance that took its trial.
- Three instances behind HAProxy: a rolling restart loses nothing; kill -9 of one mid-trial:
  every trial completes, none was ticked by two instances (one epoch after another, each
  stored tick once), each affected trial lost at most a second of ticks.
Bounded: 20 Hz, short trials, greedy robots; the whole module takes a few minutes.
"""

from __future__ import annotations

import asyncio
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import sqlalchemy as sa
from steakhouse.cli.cluster import HAPROXY, LocalCluster
from steakhouse.store.leases import LEASE_S
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

from tests.server.cluster_player import Played, enter, play, write_study
from tests.server.wsclient import recv
from tests.utils.db import fresh_postgres
from tests.utils.server import REPO, live_server

TICK_HZ = 20.0
pytestmark = pytest.mark.skipif(not Path(HAPROXY).exists(), reason="needs Debian's haproxy (.ci/run installs it)")


@pytest.fixture(scope="module")
def studies(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("cluster-studies")
    write_study(directory, "short", 200)
    write_study(directory, "long", 900, layout="island_1")  # four orders: outlasts the restarts
    return directory


@pytest.fixture(scope="module")
def cluster_db(pg_url: str) -> Iterator[str]:
    with fresh_postgres(pg_url) as url:
        yield url


def _serve_args(studies: Path) -> list[str]:
    return ["--studies-dir", str(studies), "--tick-hz", str(TICK_HZ), "--log-level", "warning"]


def _rows(url: str, trial_id: str) -> list[tuple[int, int | None]]:
    engine = sa.create_engine(url)
    try:
        with engine.connect() as conn:
            return [
                (r.tick, r.lease_epoch)
                for r in conn.execute(
                    sa.text("SELECT tick, lease_epoch FROM events WHERE trial_id = :t ORDER BY tick"), {"t": trial_id}
                )
            ]
    finally:
        engine.dispose()


def _query(url: str, sql: str, **params: object) -> list[sa.Row]:
    engine = sa.create_engine(url)
    try:
        with engine.connect() as conn:
            return list(conn.execute(sa.text(sql), params))
    finally:
        engine.dispose()


def _check_stored(url: str, played: Played) -> list[int]:
    """Every tick stored once, in order, one lease epoch after another; returns the epochs."""
    rows = _rows(url, played.trial_id)
    assert [t for t, _ in rows] == list(range(len(rows))), played.pid
    epochs = [e for _, e in rows]
    assert None not in epochs and epochs == sorted(epochs), (played.pid, epochs)
    ((status, last_tick),) = _query(url, "SELECT status, last_tick FROM trials WHERE id = :t", t=played.trial_id)
    assert status == "done" and last_tick == len(rows), (played.pid, status, last_tick, len(rows))
    return sorted(set(epochs))


def test_a_second_instance_on_one_sqlite_file_is_refused(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'one.db'}"
    with live_server(url):
        second = subprocess.run(
            [sys.executable, "-m", "steakhouse.cli.main", "serve", "--database-url", url, "--port", "0"],
            cwd=REPO, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    assert second.returncode == 1
    assert "already using the SQLite database" in second.stderr and "PostgreSQL" in second.stderr


def test_a_frozen_owner_cannot_write_over_the_instance_that_took_its_trial(
    pg_url: str, studies: Path, tmp_path: Path
) -> None:
    with fresh_postgres(pg_url) as url:
        _frozen_owner(url, studies, tmp_path)


def _frozen_owner(url: str, studies: Path, tmp_path: Path) -> None:
    with LocalCluster(url, instances=2, serve_args=_serve_args(studies), workdir=tmp_path) as cluster:
        first, second = cluster.instances["node1"], cluster.instances["node2"]

        async def go() -> tuple[str, int, int]:
            async with httpx.AsyncClient(base_url=first.url, timeout=30) as http:
                trial_id, token = await enter(http, "short", "frozen-1")
            path = f"/ws/trials/{trial_id}?token={token}"
            ws = await connect(first.url.replace("http", "ws") + path)
            tick = 0
            while tick < 30:
                message = await recv(ws, 20)
                tick = message.get("tick", tick)
            cluster.signal_instance("node1", signal.SIGSTOP)
            frozen_at = time.monotonic()
            ws.transport.abort()
            # node2 answers "try again" (4503) until node1's lease runs out, then takes over.
            refused = 0
            while True:
                ws2 = await connect(second.url.replace("http", "ws") + path)
                first_message = await recv(ws2, 20)
                if first_message["type"] == "frame":
                    break
                assert first_message["code"] == "owned_elsewhere", first_message
                with pytest.raises(ConnectionClosed):
                    await recv(ws2, 20)
                assert ws2.close_code == 4503
                refused += 1
                await asyncio.sleep(0.3)
            assert time.monotonic() - frozen_at >= LEASE_S - 0.5 and refused > 0
            taken_at = first_message["tick"]
            while (await recv(ws2, 20)).get("tick", 0) < taken_at + 20:
                pass
            cluster.signal_instance("node1", signal.SIGCONT)  # it wakes up believing it owns the trial
            end = None
            while end is None:
                message = await recv(ws2, 60)
                if message["type"] == "trial_end":
                    end = message
            assert end["status"] == "done"
            return trial_id, taken_at, end["tick"]

        trial_id, taken_at, last = asyncio.run(go())
        log = first.log_path.read_text()
        assert "lost to another instance" in log, log[-3000:]
    rows = _rows(url, trial_id)
    assert [t for t, _ in rows] == list(range(last))  # each tick once, nothing of node1's after the takeover
    before = {e for t, e in rows if t < taken_at}
    after = {e for t, e in rows if t >= taken_at}
    assert len(before) == 1 and len(after) == 1 and max(before) < min(after)
    ((status,),) = _query(url, "SELECT status FROM trials WHERE id = :t", t=trial_id)
    assert status == "done"


@pytest.fixture(scope="module")
def three(cluster_db: str, studies: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[LocalCluster]:
    with LocalCluster(
        cluster_db, instances=3, serve_args=_serve_args(studies), workdir=tmp_path_factory.mktemp("three")
    ) as cluster:
        yield cluster


async def _players(cluster: LocalCluster, study: str, n: int, tag: str) -> tuple[list[Played], asyncio.Future]:
    """n participants playing through the proxy; returns once each has played a second."""
    records = [Played(f"{tag}-{i}") for i in range(n)]
    tasks = asyncio.gather(*(play(cluster.base_url, study, r, seed=i, timeout=240.0) for i, r in enumerate(records)))
    deadline = time.monotonic() + 120.0
    while min(r.ticks_seen for r in records) < TICK_HZ:
        assert time.monotonic() < deadline and not tasks.done(), [(r.pid, r.ticks_seen) for r in records]
        await asyncio.sleep(0.1)
    return records, tasks


@pytest.mark.slow
def test_a_rolling_restart_of_three_instances_loses_nothing(three: LocalCluster) -> None:
    async def go() -> list[Played]:
        records, tasks = await _players(three, "long", 10, "rolling")
        for name in three.instances:
            await asyncio.to_thread(three.stop_instance, name)
            await asyncio.to_thread(three.start_instance, name)
            await asyncio.sleep(2.5)  # the proxy's checks see it up again (rise 2, every 1 s)
        await tasks
        return records

    played = asyncio.run(go())
    moved = 0
    for record in played:
        assert record.end is not None and record.end["status"] == "done", (record.pid, record.errors)
        assert record.lost_ticks() == [0] * len(record.lost_ticks()), (record.pid, record.lost_ticks())
        moved += len(_check_stored(three.database_url, record)) > 1
    assert moved >= 3  # the restarts did move trials between instances
    print(f"rolling restart: {moved} of {len(played)} trials moved between instances, none lost a tick")


@pytest.mark.slow
def test_kill_9_of_one_of_three_instances_mid_trial(three: LocalCluster) -> None:
    async def go() -> tuple[list[Played], str, dict[str, int]]:
        records, tasks = await _players(three, "short", 20, "kill")
        owners = _query(
            three.database_url,
            "SELECT owner, trial_id, epoch FROM trial_leases WHERE owner IS NOT NULL AND expires_at > :now",
            now=time.time(),
        )
        by_owner: dict[str, dict[str, int]] = {}
        for owner, trial_id, epoch in owners:
            by_owner.setdefault(owner, {})[trial_id] = epoch
        victim = max(by_owner, key=lambda o: len(by_owner[o]))
        three.signal_instance(victim, signal.SIGKILL)
        await tasks
        return records, victim, by_owner[victim]

    played, victim, affected = asyncio.run(go())
    assert affected, "the killed instance ran no trial"
    for record in played:
        assert record.end is not None and record.end["status"] == "done", (record.pid, record.errors, record.closes)
        epochs = _check_stored(three.database_url, record)
        lost = record.lost_ticks()
        if record.trial_id in affected:  # resumed by another instance, under a newer lease
            assert max(epochs) > affected[record.trial_id], (record.pid, epochs)
            assert lost and max(lost) <= TICK_HZ * 1.0, (record.pid, lost)
        else:
            assert sum(lost) == 0, (record.pid, lost)
    worst = max(max(r.lost_ticks() or [0]) for r in played if r.trial_id in affected)
    print(f"kill -9 of {victim}: {len(affected)} of {len(played)} trials moved, at most {worst} ticks lost")
    three.start_instance(victim)  # (the fixture stops all three)
