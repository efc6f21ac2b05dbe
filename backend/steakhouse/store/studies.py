"""Data access for studies and their config versions.

Functions flush but never commit: the caller owns the transaction (one unit of work per
request or game-loop batch).
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select, update
from sqlalchemy.orm import Session

from steakhouse.store.models import Study, StudyVersion


def get_study(session: Session, *, slug: str) -> Study | None:
    return session.scalars(select(Study).where(Study.slug == slug)).one_or_none()


def list_studies(session: Session) -> list[Study]:
    return list(session.scalars(select(Study).order_by(Study.slug)))


def current_version(session: Session, *, study_id: int) -> StudyVersion | None:
    """The newest version: the one new participants are enrolled under."""
    return session.scalars(
        select(StudyVersion).where(StudyVersion.study_id == study_id).order_by(StudyVersion.version.desc()).limit(1)
    ).one_or_none()


def latest_version_from(session: Session, *, study_id: int, origin: str) -> StudyVersion | None:
    return session.scalars(
        select(StudyVersion)
        .where(StudyVersion.study_id == study_id, StudyVersion.origin == origin)
        .order_by(StudyVersion.version.desc())
        .limit(1)
    ).one_or_none()


def create_study(session: Session, *, slug: str) -> Study:
    study = Study(slug=slug, enrollment_seq=0)
    session.add(study)
    session.flush()
    return study


def add_version(
    session: Session,
    *,
    study: Study,
    config: dict[str, Any],
    config_hash: str,
    origin: str,
    source_text: str | None,
    warnings: list[str],
) -> StudyVersion:
    number = (session.scalar(select(func.max(StudyVersion.version)).where(StudyVersion.study_id == study.id)) or 0) + 1
    version = StudyVersion(
        study_id=study.id,
        version=number,
        config=config,
        config_hash=config_hash,
        origin=origin,
        source_text=source_text,
        warnings=warnings,
    )
    session.add(version)
    session.flush()
    return version


def lock_study(session: Session, *, study_id: int) -> None:
    """Serialise enrolments into one study until the transaction ends.

    An UPDATE as the transaction's first write takes PostgreSQL's row lock on the study (a
    concurrent enrolment waits here, then sees the committed rows) and SQLite's database write
    lock. Call it before counting orders, at the start of a fresh transaction.
    """
    session.execute(update(Study).where(Study.id == study_id).values(enrollment_seq=Study.enrollment_seq + 1))
