"""An instance's presence lock (issue 25, item 4): a lease whose owner's database session is gone
(killed) is taken at once; one whose owner is present (alive, or frozen but connected) is held
until it expires. PostgreSQL only: SQLite has one instance."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
from steakhouse.store import leases
from steakhouse.store.db import Database
from steakhouse.store.presence import Presence, owner_present

from tests.store.test_store_data import TRIAL, make_participant

NOW = 1_000_000.0

HOLDER = """
import sys, time
from steakhouse.store.db import Database
from steakhouse.store.presence import Presence
presence = Presence(Database(sys.argv[1]).engine, "victim")
assert presence.hold()
print("held", flush=True)
time.sleep(600)
"""


@pytest.fixture
def pg(db: Database) -> Database:
    if db.engine.dialect.name != "postgresql":
        pytest.skip("presence is PostgreSQL's")
    return db


def _present(db: Database, owner: str) -> bool:
    with db.session() as s:
        return owner_present(s, owner)


def test_a_present_owner_keeps_its_lease_an_absent_one_loses_it_at_once(pg: Database) -> None:
    make_participant(pg)
    alive = Presence(pg.engine, "a")
    assert alive.hold()
    assert _present(pg, "a") and not _present(pg, "b")
    with pg.session() as s:
        a = leases.acquire(s, trial_id=TRIAL, owner="a", now=NOW)
        s.commit()
    with pg.session() as s, pytest.raises(leases.LeaseHeld):
        leases.acquire(s, trial_id=TRIAL, owner="b", now=NOW + 1)
    alive.release()  # its session ends, as when the process dies
    assert not _present(pg, "a")
    with pg.session() as s:  # well inside the lease: taken anyway, with a newer epoch
        b = leases.acquire(s, trial_id=TRIAL, owner="b", now=NOW + 1)
        s.commit()
    assert b.epoch == a.epoch + 1
    with pg.session() as s, pytest.raises(leases.LeaseLost):
        leases.fence(s, a, now=NOW + 2)


def test_a_second_holder_of_the_same_name_is_refused_and_keep_takes_it_back(pg: Database) -> None:
    first, second = Presence(pg.engine, "same"), Presence(pg.engine, "same")
    assert first.hold()
    assert not second.hold()
    first.release()
    second.keep()  # no connection yet: takes the lock now that it is free
    assert second.held and _present(pg, "same")
    second.release()


def test_kill_9_drops_the_presence_within_moments(pg: Database) -> None:
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, pg.url], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "held"
        assert _present(pg, "victim")
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 10
        while _present(pg, "victim") and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not _present(pg, "victim")
    finally:
        if proc.poll() is None:
            proc.kill()
