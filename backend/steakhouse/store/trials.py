"""Data access for trials and their per-tick events: what the game loop reads and writes.

The websocket game loop (server/game/) uses these:
    get_trial_for_participant(session, trial_id=, participant_id=)   the token check
    update_trial_progress(session, trial_id=, status=, last_tick=, last_state=)
    append_events(session, trial_id=, rows=[{"tick": int, "payload": {...}}, ...])
    finish_trial(session, trial_id=, status="done"|"abandoned", metrics={...})
Each flushes; the caller commits (e.g. one commit per second of events plus progress).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from sqlalchemy import insert, select, update
from sqlalchemy.orm import Session

from steakhouse.store.models import Event, Participant, Trial
from steakhouse.store.types import utcnow

PENDING = "pending"
RUNNING = "running"
PAUSED = "paused"
INTERRUPTED = "interrupted"
DONE = "done"
ABANDONED = "abandoned"
# A trial in one of these is over: the flow moves on to its questionnaire or the next trial.
FINISHED: frozenset[str] = frozenset({DONE, ABANDONED})
UNFINISHED: frozenset[str] = frozenset({PENDING, RUNNING, PAUSED, INTERRUPTED})
STATUSES: frozenset[str] = FINISHED | UNFINISHED


def get_trial(session: Session, *, trial_id: str) -> Trial | None:
    return session.get(Trial, trial_id)


def get_trial_for_participant(session: Session, *, trial_id: str, participant_id: str) -> Trial | None:
    """The trial only if it belongs to this participant; None otherwise (never another's)."""
    return session.scalars(
        select(Trial).where(Trial.id == trial_id, Trial.participant_id == participant_id)
    ).one_or_none()


def create_trial(
    session: Session,
    *,
    trial_id: str,
    participant_id: str,
    position: int,
    practice: bool,
    planner: str,
    planner_params: Mapping[str, Any],
    layout: str,
    seed: int,
    view: str = "top_down",
) -> Trial:
    trial = Trial(
        id=trial_id,
        participant_id=participant_id,
        position=position,
        practice=practice,
        planner=planner,
        planner_params=dict(planner_params),
        layout=layout,
        view=view,
        seed=seed,
        status=PENDING,
    )
    session.add(trial)
    session.flush()
    return trial


def _check_status(status: str) -> None:
    if status not in STATUSES:
        raise ValueError(f"unknown trial status {status!r} (one of {', '.join(sorted(STATUSES))})")


def update_trial_progress(
    session: Session,
    *,
    trial_id: str,
    status: str | None = None,
    last_tick: int | None = None,
    last_state: dict[str, Any] | None = None,
) -> Trial:
    """Record a running trial's status and resume point; also marks its participant active.

    The first move to "running" stamps `started_at`. A finished trial is not reopened.
    """
    trial = session.get(Trial, trial_id)
    if trial is None:
        raise LookupError(f"no trial {trial_id!r}")
    if status is not None:
        _check_status(status)
        if status in FINISHED:
            raise ValueError("use finish_trial to end a trial")
        if trial.status in FINISHED:
            raise ValueError(f"trial {trial_id!r} is already {trial.status}")
        trial.status = status
        if status == RUNNING and trial.started_at is None:
            trial.started_at = utcnow()
    if last_tick is not None:
        trial.last_tick = last_tick
    if last_state is not None:
        trial.last_state = last_state
    trial.updated_at = utcnow()
    participant = session.get(Participant, trial.participant_id)
    if participant is not None:
        participant.last_active_at = utcnow()
    session.flush()
    return trial


def finish_trial(session: Session, *, trial_id: str, status: str, metrics: Mapping[str, Any]) -> Trial:
    """End a trial ("done" or "abandoned") with its final metrics. Idempotent for the same end."""
    if status not in FINISHED:
        raise ValueError(f"a trial finishes as one of {sorted(FINISHED)}, not {status!r}")
    trial = session.get(Trial, trial_id)
    if trial is None:
        raise LookupError(f"no trial {trial_id!r}")
    if trial.status in FINISHED and trial.status != status:
        raise ValueError(f"trial {trial_id!r} already ended as {trial.status}")
    now = utcnow()
    trial.status = status
    trial.metrics = dict(metrics)
    trial.started_at = trial.started_at or now
    trial.ended_at = trial.ended_at or now
    trial.updated_at = now
    participant = session.get(Participant, trial.participant_id)
    if participant is not None:
        participant.last_active_at = now
    session.flush()
    return trial


def trials_with_status(session: Session, *, statuses: Iterable[str]) -> list[Trial]:
    """Trials in any of these statuses (the game loop's crash recovery finds 'running' ones)."""
    return list(session.scalars(select(Trial).where(Trial.status.in_(list(statuses))).order_by(Trial.id)))


def append_events(
    session: Session, *, trial_id: str, rows: Iterable[Mapping[str, Any]], lease_epoch: int | None = None
) -> int:
    """Bulk-insert tick rows ({"tick": int, "payload": dict}); returns how many were written.

    (trial_id, tick) is unique: writing a tick twice raises IntegrityError, so a replayed
    batch after a reconnect must start after the trial's `last_tick`. `lease_epoch`: the trial
    lease they were written under (store/leases.py).
    """
    now = utcnow()
    values = [
        {
            "trial_id": trial_id,
            "tick": int(r["tick"]),
            "payload": r["payload"],
            "created_at": now,
            "lease_epoch": lease_epoch,
        }
        for r in rows
    ]
    if values:
        session.execute(insert(Event), values)
    return len(values)


def record_progress_bulk(session: Session, *, progress: Iterable[Mapping[str, Any]]) -> None:
    """Many trials' resume points in two statements (the game loop's periodic flush): each item
    {"trial_id", "last_tick", "last_state"}; their participants are marked active. No status
    change here: that goes through update_trial_progress."""
    items = list(progress)
    if not items:
        return
    now = utcnow()
    session.execute(
        update(Trial),
        [
            {"id": p["trial_id"], "last_tick": p["last_tick"], "last_state": p["last_state"], "updated_at": now}
            for p in items
        ],
    )
    owners = select(Trial.participant_id).where(Trial.id.in_([p["trial_id"] for p in items]))
    session.execute(update(Participant).where(Participant.id.in_(owners)).values(last_active_at=now))


def append_events_bulk(session: Session, *, rows: Iterable[Mapping[str, Any]]) -> int:
    """Tick rows of several trials in one insert: {"trial_id", "tick", "payload"} each, and
    optionally "lease_epoch"."""
    now = utcnow()
    values = [
        {
            "trial_id": r["trial_id"],
            "tick": int(r["tick"]),
            "payload": r["payload"],
            "created_at": now,
            "lease_epoch": r.get("lease_epoch"),
        }
        for r in rows
    ]
    if values:
        session.execute(insert(Event), values)
    return len(values)


def list_events(session: Session, *, trial_id: str, after_tick: int = -1, limit: int = 1000) -> list[Event]:
    return list(
        session.scalars(
            select(Event).where(Event.trial_id == trial_id, Event.tick > after_tick).order_by(Event.tick).limit(limit)
        )
    )
