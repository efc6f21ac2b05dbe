"""Trial leases on both databases: taking, renewing, fencing, handing over, freeing."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from steakhouse.store import leases, trials
from steakhouse.store.db import Database
from steakhouse.store.presence import Presence

from tests.store.test_store_data import TRIAL, make_participant

NOW = 1_000_000.0


@pytest.fixture
def a_present(db: Database) -> Iterator[Presence]:
    """Instance "a" alive: holding its presence lock (PostgreSQL; a no-op on SQLite)."""
    presence = Presence(db.engine, "a")
    presence.hold()
    yield presence
    presence.release()


def test_a_lease_is_taken_once_until_it_lapses(db: Database, a_present: Presence) -> None:
    make_participant(db)
    with db.session() as s:
        a = leases.acquire(s, trial_id=TRIAL, owner="a", now=NOW)
        s.commit()
    with db.session() as s, pytest.raises(leases.LeaseHeld) as held:
        leases.acquire(s, trial_id=TRIAL, owner="b", now=NOW + 1)
    assert held.value.owner == "a"
    with db.session() as s:  # a stopped renewing: b takes it with a newer epoch
        b = leases.acquire(s, trial_id=TRIAL, owner="b", now=NOW + leases.LEASE_S + 0.1)
        s.commit()
    assert b.epoch == a.epoch + 1
    with db.session() as s:  # a comes back: every write of it is refused, b's go on
        assert leases.renew(s, [b], now=NOW + 5) == set()
        with pytest.raises(leases.LeaseLost):
            leases.fence(s, a, now=NOW + 5)
        leases.fence(s, b, now=NOW + 5)
        s.commit()


def test_renewal_keeps_a_lapsed_lease_nobody_took(db: Database, a_present: Presence) -> None:
    make_participant(db)
    with db.session() as s:
        a = leases.acquire(s, trial_id=TRIAL, owner="a", now=NOW)
        s.commit()
    with db.session() as s:  # the database was away for a minute: a still owns it
        assert leases.renew(s, [a], now=NOW + 60) == set()
        s.commit()
    with db.session() as s, pytest.raises(leases.LeaseHeld):
        leases.acquire(s, trial_id=TRIAL, owner="b", now=NOW + 61)


def test_a_paused_trial_goes_to_whoever_its_participant_reaches(db: Database) -> None:
    make_participant(db)
    with db.session() as s:
        a = leases.acquire(s, trial_id=TRIAL, owner="a", now=NOW)
        trials.update_trial_progress(s, trial_id=TRIAL, status=trials.PAUSED)
        s.commit()
    with db.session() as s:
        b = leases.acquire(s, trial_id=TRIAL, owner="b", now=NOW + 1)
        s.commit()
    assert b.epoch > a.epoch
    with db.session() as s:
        assert leases.renew(s, [a], now=NOW + 1.5) == {TRIAL}


def test_freed_and_stale_leases(db: Database) -> None:
    make_participant(db)
    with db.session() as s:
        trials.update_trial_progress(s, trial_id=TRIAL, status=trials.RUNNING)
        assert leases.stale_trials(s, statuses=[trials.RUNNING], now=NOW) == [(TRIAL, float("inf"))]
        a = leases.acquire(s, trial_id=TRIAL, owner="a", now=NOW)
        s.commit()
    with db.session() as s:
        assert leases.stale_trials(s, statuses=[trials.RUNNING], now=NOW + 1) == []
        late = NOW + leases.LEASE_S + 2
        assert leases.stale_trials(s, statuses=[trials.RUNNING], now=late) == [(TRIAL, pytest.approx(2.0))]
        # Even the lease's own instance does not take a live lease as a stale one.
        assert leases.take_stale(s, trial_id=TRIAL, owner="a", now=NOW + 1, min_stale=float("inf")) is None
        assert leases.take_stale(s, trial_id=TRIAL, owner="b", now=late, min_stale=5.0) is None
        leases.release(s, leases.Lease(TRIAL, "a", a.epoch + 5))  # not ours (another epoch): no effect
        assert leases.take_stale(s, trial_id=TRIAL, owner="a", now=NOW + 1, min_stale=float("inf")) is None
        assert leases.release_owner(s, owner="a") == 1  # a restarted: its old leases are free
        c = leases.take_stale(s, trial_id=TRIAL, owner="c", now=NOW + 1, min_stale=float("inf"))
        s.commit()
    assert c is not None and c.epoch == a.epoch + 1
