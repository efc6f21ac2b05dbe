"""Data access for participants and their bearer tokens (stored as hashes only)."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import case, delete, func, select
from sqlalchemy.orm import Session, selectinload

from steakhouse.store.models import Participant, ParticipantToken
from steakhouse.store.types import utcnow

# Participant.status values; "abandoned" and "excluded" are derived (see derived_status).
CONSENT_PENDING = "consent_pending"
IN_PROGRESS = "in_progress"
COMPLETED = "completed"
# Failed the browser check before consent: kept with the reason, holding no order and no trials.
SCREENED_OUT = "screened_out"


@dataclass(frozen=True, slots=True)
class CheckRecord:
    """One browser check's outcome and figures, as stored on the participant."""

    passed: bool
    reason: str | None
    rtt_ms: float | None
    window_width: int
    window_height: int
    webgl: bool | None
    touch: bool | None
    ua_family: str


def get_participant(session: Session, *, participant_id: str) -> Participant | None:
    return session.get(Participant, participant_id)


def get_by_external_key(session: Session, *, study_id: int, external_key: str) -> Participant | None:
    return session.scalars(
        select(Participant).where(Participant.study_id == study_id, Participant.external_key == external_key)
    ).one_or_none()


def participant_for_token(session: Session, *, token_hash: str) -> Participant | None:
    return session.scalars(
        select(Participant)
        .join(ParticipantToken, ParticipantToken.participant_id == Participant.id)
        .where(ParticipantToken.token_hash == token_hash)
    ).one_or_none()


def add_token(session: Session, *, participant_id: str, token_hash: str) -> None:
    session.add(ParticipantToken(participant_id=participant_id, token_hash=token_hash))
    session.flush()


def prune_tokens(session: Session, *, participant_id: str, newest_hash: str, keep: int) -> None:
    """Deletes all but `keep` of the participant's tokens: `newest_hash` (the one just handed
    out, kept whatever the clock says) and the most recent others."""
    others = (
        select(ParticipantToken.token_hash)
        .where(ParticipantToken.participant_id == participant_id, ParticipantToken.token_hash != newest_hash)
        .order_by(ParticipantToken.created_at.desc(), ParticipantToken.token_hash)
        .limit(max(0, keep - 1))
    )
    session.execute(
        delete(ParticipantToken).where(
            ParticipantToken.participant_id == participant_id,
            ParticipantToken.token_hash != newest_hash,
            ParticipantToken.token_hash.not_in(others.scalar_subquery()),
        )
    )


def create_participant(
    session: Session,
    *,
    participant_id: str,
    study_id: int,
    study_version_id: int,
    external_key: str,
    external_ids: dict[str, str],
    order_index: int | None,
    order_key: str | None,
) -> Participant:
    """A new participant: with an order (consent pending), or without one (screened out)."""
    now = utcnow()
    participant = Participant(
        id=participant_id,
        study_id=study_id,
        study_version_id=study_version_id,
        external_key=external_key,
        external_ids=external_ids,
        order_index=order_index,
        order_key=order_key,
        status=CONSENT_PENDING if order_key is not None else SCREENED_OUT,
        created_at=now,
        last_active_at=now,
    )
    session.add(participant)
    session.flush()
    return participant


def list_participants(session: Session, *, study_id: int) -> list[Participant]:
    return list(
        session.scalars(
            select(Participant)
            .where(Participant.study_id == study_id)
            .options(selectinload(Participant.trials))
            .order_by(Participant.created_at, Participant.id)
        )
    )


def order_fill(session: Session, *, study_id: int, active_since: datetime) -> dict[str, dict[str, int]]:
    """Per order key: completed, in_progress (active since the cutoff), abandoned, excluded.

    Only `completed` + `in_progress` hold a counterbalancing slot: excluded participants never
    do, and unfinished sessions idle since before `active_since` have timed out. Screened-out
    participants hold no order at all.
    """
    excluded = Participant.excluded_at.is_not(None)
    done = Participant.status == COMPLETED
    active = Participant.last_active_at >= active_since
    bucket = case(
        (excluded, "excluded"),
        (done, "completed"),
        (active, "in_progress"),
        else_="abandoned",
    )
    rows = session.execute(
        select(Participant.order_key, bucket, func.count())
        .where(Participant.study_id == study_id)
        .group_by(Participant.order_key, bucket)
    )
    fill: dict[str, dict[str, int]] = {}
    for key, kind, count in rows:
        if key is None:  # screened out: no order
            continue
        entry = fill.setdefault(key, {"completed": 0, "in_progress": 0, "abandoned": 0, "excluded": 0})
        entry[kind] = count
    return fill


def give_order(session: Session, *, participant: Participant, order_index: int, order_key: str) -> None:
    """A screened-out participant who has now passed the check takes an order."""
    participant.order_index = order_index
    participant.order_key = order_key
    participant.status = CONSENT_PENDING
    participant.last_active_at = utcnow()
    session.flush()


def record_check(session: Session, *, participant: Participant, check: CheckRecord) -> None:
    """Store the latest browser check's figures and outcome (earlier attempts are counted)."""
    participant.check_result = "passed" if check.passed else "failed"
    participant.check_reason = check.reason
    participant.check_rtt_ms = check.rtt_ms
    participant.check_window_width = check.window_width
    participant.check_window_height = check.window_height
    participant.check_webgl = check.webgl
    participant.check_touch = check.touch
    participant.check_ua_family = check.ua_family
    participant.check_attempts = (participant.check_attempts or 0) + 1
    participant.checked_at = utcnow()
    participant.last_active_at = participant.checked_at
    session.flush()


def count_screened_out(session: Session, *, study_id: int) -> int:
    return (
        session.scalar(select(func.count()).where(Participant.study_id == study_id, Participant.status == SCREENED_OUT))
        or 0
    )


def touch(session: Session, *, participant_id: str) -> None:
    """Mark the participant active now (keeps their counterbalancing slot from timing out)."""
    participant = session.get(Participant, participant_id)
    if participant is not None:
        participant.last_active_at = utcnow()
        session.flush()


def record_consent(session: Session, *, participant: Participant) -> None:
    if participant.consented_at is None:
        participant.consented_at = utcnow()
        participant.status = IN_PROGRESS
    participant.last_active_at = utcnow()
    session.flush()


def mark_completed(session: Session, *, participant: Participant) -> None:
    if participant.completed_at is None:
        participant.completed_at = utcnow()
        participant.status = COMPLETED
        session.flush()


def exclude(session: Session, *, participant: Participant, reason: str) -> None:
    """Exclusion keeps every row; it only flags the participant (and frees their slot)."""
    participant.excluded_at = participant.excluded_at or utcnow()
    participant.exclusion_reason = reason
    session.flush()


def derived_status(participant: Participant, *, active_since: datetime) -> str:
    if participant.excluded_at is not None:
        return "excluded"
    if participant.status in (COMPLETED, SCREENED_OUT):
        return participant.status
    if participant.last_active_at < active_since:
        return "abandoned"
    return participant.status


def count_by_version(session: Session, *, study_id: int) -> dict[int, int]:
    rows = session.execute(
        select(Participant.study_version_id, func.count())
        .where(Participant.study_id == study_id)
        .group_by(Participant.study_version_id)
    )
    return {version_id: count for version_id, count in rows}
