"""Trial leases: which server instance runs a live trial, fenced by an epoch.

Several `steakhouse serve` instances can share one PostgreSQL. A trial is played by the instance
holding its lease (a `trial_leases` row: owner, epoch, expiry). Taking a lease bumps its epoch;
every write of the trial's rows first locks the lease row and checks that the writer's
(owner, epoch) is still the current one, in the same transaction as the write. So an instance
that was frozen or cut off while another took over can never write over the new owner: its
epoch is stale, its write is refused, it drops the trial.

A lease can be taken when it is free, expired (its owner stopped renewing: dead or frozen), held
by the same owner name (a restarted instance), held by an owner whose database session is gone
(killed: store/presence.py, PostgreSQL's advisory locks), or when the trial is paused (its
participant is away, so nothing runs: the instance they reconnect to takes it). Renewing needs
only the same (owner, epoch), even past the expiry: an owner that lost the database for a while
and was not replaced keeps its trials. Expiry uses the instances' wall clocks (unix time): they only decide
when a lease may be taken over, never whether a write is safe (the epoch does).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, cast

from sqlalchemy import CursorResult, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from steakhouse.store.models import Trial, TrialLease
from steakhouse.store.presence import owner_present

PAUSED = "paused"
LEASE_S = 3.0  # a lease not renewed for this long may be taken over (renewed with each flush)


@dataclass(frozen=True, slots=True)
class Lease:
    trial_id: str
    owner: str
    epoch: int


class LeaseHeld(Exception):
    """Another live instance runs this trial right now."""

    def __init__(self, trial_id: str, owner: str | None, expires_in: float) -> None:
        super().__init__(f"trial {trial_id} is run by instance {owner!r} (lease for {expires_in:.1f}s more)")
        self.trial_id, self.owner, self.expires_in = trial_id, owner, expires_in


class LeaseLost(Exception):
    """The writer's lease is no longer the trial's current one: another instance took over."""

    def __init__(self, trial_ids: Iterable[str]) -> None:
        self.trial_ids = frozenset(trial_ids)
        super().__init__(f"lease lost for {', '.join(sorted(self.trial_ids))}")


def _locked(session: Session, trial_id: str) -> TrialLease | None:
    return session.scalars(select(TrialLease).where(TrialLease.trial_id == trial_id).with_for_update()).one_or_none()


def acquire(session: Session, *, trial_id: str, owner: str, now: float, ttl: float = LEASE_S) -> Lease:
    """Take the trial's lease for `owner` with a new epoch, or raise LeaseHeld. Locks the lease
    row until the caller's commit, so the caller's reads after this see every row the previous
    owner could ever write."""
    row = _locked(session, trial_id)
    if row is None:
        try:
            with session.begin_nested():
                session.add(TrialLease(trial_id=trial_id, owner=owner, epoch=1, expires_at=now + ttl))
            return Lease(trial_id, owner, 1)
        except IntegrityError:  # another instance created it at the same moment
            row = _locked(session, trial_id)
            assert row is not None
    if row.owner not in (None, owner) and row.expires_at > now:
        status = session.scalar(select(Trial.status).where(Trial.id == trial_id))
        # An owner whose database session is gone (killed) is not waited for (store/presence.py).
        if status != PAUSED and owner_present(session, row.owner):
            raise LeaseHeld(trial_id, row.owner, row.expires_at - now)
    row.owner, row.epoch, row.expires_at = owner, row.epoch + 1, now + ttl
    session.flush()
    return Lease(trial_id, owner, row.epoch)


def take_stale(session: Session, *, trial_id: str, owner: str, now: float, min_stale: float) -> Lease | None:
    """Take the lease only if, checked under its row lock, nobody has renewed it for
    `min_stale` seconds (inf: only a free or never-taken lease). None otherwise: an instance
    (maybe this very one, for a participant who just came back) runs the trial now."""
    row = _locked(session, trial_id)
    stale = float("inf") if row is None or row.owner is None else now - row.expires_at
    if stale < min_stale:
        return None
    try:
        return acquire(session, trial_id=trial_id, owner=owner, now=now)
    except LeaseHeld:
        return None


def renew(session: Session, leases: Sequence[Lease], *, now: float, ttl: float = LEASE_S) -> set[str]:
    """Lock these leases and extend the ones still current; returns the trial ids whose lease
    is lost (taken over). Call it first in a transaction that writes those trials' rows, and
    write only the ones not returned."""
    if not leases:
        return set()
    rows = session.execute(
        select(TrialLease.trial_id, TrialLease.owner, TrialLease.epoch)
        .where(TrialLease.trial_id.in_([lease.trial_id for lease in leases]))
        .with_for_update()
    ).all()
    current = {r.trial_id: (r.owner, r.epoch) for r in rows}
    held = [lease.trial_id for lease in leases if current.get(lease.trial_id) == (lease.owner, lease.epoch)]
    if held:
        session.execute(update(TrialLease).where(TrialLease.trial_id.in_(held)).values(expires_at=now + ttl))
    return {lease.trial_id for lease in leases} - set(held)


def fence(session: Session, lease: Lease, *, now: float, ttl: float = LEASE_S) -> None:
    """renew() for one trial, raising LeaseLost when it is gone."""
    lost = renew(session, [lease], now=now, ttl=ttl)
    if lost:
        raise LeaseLost(lost)


def release(session: Session, lease: Lease) -> None:
    """Give the lease up (anyone may take it at once); a no-op when it is no longer ours."""
    session.execute(
        update(TrialLease)
        .where(TrialLease.trial_id == lease.trial_id, TrialLease.owner == lease.owner, TrialLease.epoch == lease.epoch)
        .values(owner=None, expires_at=0.0)
    )


def release_owner(session: Session, *, owner: str | None) -> int:
    """Free every lease of `owner` (None: every lease): at the start of an instance whose
    previous life held them (same name), or on SQLite, where only one instance can run."""
    statement = update(TrialLease).values(owner=None, expires_at=0.0)
    if owner is not None:
        statement = statement.where(TrialLease.owner == owner)
    # An UPDATE's result is a CursorResult (session.execute is typed with the general Result).
    result = cast(CursorResult[Any], session.execute(statement))
    return result.rowcount or 0


def stale_trials(session: Session, *, statuses: Sequence[str], now: float) -> list[tuple[str, float]]:
    """Trials in these statuses that no live instance runs (lease missing, free or expired),
    with how long their lease has been stale (seconds; a large number when never leased)."""
    rows = session.execute(
        select(Trial.id, TrialLease.owner, TrialLease.expires_at)
        .outerjoin(TrialLease, TrialLease.trial_id == Trial.id)
        .where(Trial.status.in_(list(statuses)))
        .order_by(Trial.id)
    ).all()
    found = []
    for trial_id, owner, expires_at in rows:
        if owner is None or expires_at is None or expires_at <= now:
            found.append((trial_id, float("inf") if owner is None or expires_at is None else now - expires_at))
    return found
