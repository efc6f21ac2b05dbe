"""The ORM tables. Schema changes go through an Alembic migration in `migrations/versions/`.

Ids of participants and trials are random strings (`secrets`), so a URL never enumerates other
people's data; the bearer token check is what protects them, the ids only avoid leaking counts.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    BigInteger,
    Boolean,
    Float,
    ForeignKey,
    Index,
    Integer,
    MetaData,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

from steakhouse.store.types import BigIntPK, JSONType, UTCDateTime, utcnow

# Named constraints, so migrations can drop and alter them on both backends.
NAMING = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING)


class Study(Base):
    """A study by slug; its configs live in `study_versions`, the newest being current."""

    __tablename__ = "studies"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    slug: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    # Bumped by every enrolment: the UPDATE takes the row lock (PostgreSQL) or the write lock
    # (SQLite) that serialises counterbalancing for this study.
    enrollment_seq: Mapped[int] = mapped_column(Integer, default=0)

    versions: Mapped[list[StudyVersion]] = relationship(back_populates="study", order_by="StudyVersion.version")


class StudyVersion(Base):
    __tablename__ = "study_versions"
    __table_args__ = (UniqueConstraint("study_id", "version"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("studies.id", ondelete="CASCADE"))
    version: Mapped[int] = mapped_column(Integer)
    config: Mapped[dict[str, Any]] = mapped_column(JSONType)
    config_hash: Mapped[str] = mapped_column(String(64))
    # "file:<path>" when loaded from studies/ at startup, "admin" when put through the admin API.
    origin: Mapped[str] = mapped_column(String(500))
    source_text: Mapped[str | None] = mapped_column(Text, nullable=True)
    warnings: Mapped[list[str]] = mapped_column(JSONType, default=list)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)

    study: Mapped[Study] = relationship(back_populates="versions")


class Participant(Base):
    __tablename__ = "participants"
    __table_args__ = (
        UniqueConstraint("study_id", "external_key"),
        Index("ix_participants_study_order", "study_id", "order_key"),
    )

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("studies.id", ondelete="CASCADE"))
    study_version_id: Mapped[int] = mapped_column(ForeignKey("study_versions.id"))
    # The identifying recruitment id, "<KEY>:<value>" (e.g. "PROLIFIC_PID:5f3a..."): the resume key.
    external_key: Mapped[str] = mapped_column(String(200))
    external_ids: Mapped[dict[str, str]] = mapped_column(JSONType)
    # None while screened out: a participant who failed the browser check holds no order.
    order_index: Mapped[int | None] = mapped_column(Integer, nullable=True)
    order_key: Mapped[str | None] = mapped_column(String(1000), nullable=True)
    status: Mapped[str] = mapped_column(String(20), default="consent_pending")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    last_active_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    consented_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    completed_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    excluded_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    exclusion_reason: Mapped[str | None] = mapped_column(Text, nullable=True)
    # The latest browser and connection check before consent (None: never checked, e.g. bots).
    check_result: Mapped[str | None] = mapped_column(String(10), nullable=True)  # passed | failed
    check_reason: Mapped[str | None] = mapped_column(Text, nullable=True)
    check_rtt_ms: Mapped[float | None] = mapped_column(Float, nullable=True)
    check_window_width: Mapped[int | None] = mapped_column(Integer, nullable=True)
    check_window_height: Mapped[int | None] = mapped_column(Integer, nullable=True)
    check_webgl: Mapped[bool | None] = mapped_column(Boolean, nullable=True)
    check_touch: Mapped[bool | None] = mapped_column(Boolean, nullable=True)
    check_ua_family: Mapped[str | None] = mapped_column(String(40), nullable=True)
    check_attempts: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    checked_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)

    study_version: Mapped[StudyVersion] = relationship()
    trials: Mapped[list[Trial]] = relationship(back_populates="participant", order_by="Trial.position")


class ParticipantToken(Base):
    """Bearer tokens, stored as SHA-256 of the secret. Re-entry issues another token."""

    __tablename__ = "participant_tokens"

    token_hash: Mapped[str] = mapped_column(String(64), primary_key=True)
    participant_id: Mapped[str] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), index=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class Trial(Base):
    __tablename__ = "trials"
    __table_args__ = (UniqueConstraint("participant_id", "position"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    participant_id: Mapped[str] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), index=True)
    position: Mapped[int] = mapped_column(Integer)
    practice: Mapped[bool] = mapped_column(Boolean, default=False)
    planner: Mapped[str] = mapped_column(String(64))
    planner_params: Mapped[dict[str, Any]] = mapped_column(JSONType, default=dict)
    layout: Mapped[str] = mapped_column(String(64))
    # How the participant sees this trial: top_down | first_person (a study factor, or fixed).
    view: Mapped[str] = mapped_column(String(20), default="top_down", server_default="top_down")
    seed: Mapped[int] = mapped_column(BigInteger)
    # pending | running | paused | interrupted | done | abandoned
    status: Mapped[str] = mapped_column(String(20), default="pending")
    started_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    ended_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow, onupdate=utcnow)
    metrics: Mapped[dict[str, Any] | None] = mapped_column(JSONType, nullable=True)
    # The engine state at `last_tick`, for resuming after a disconnect or a server restart.
    last_state: Mapped[dict[str, Any] | None] = mapped_column(JSONType, nullable=True)
    last_tick: Mapped[int | None] = mapped_column(Integer, nullable=True)

    participant: Mapped[Participant] = relationship(back_populates="trials")


class Event(Base):
    """One row per tick of a trial, written in batches by the game loop."""

    __tablename__ = "events"
    __table_args__ = (UniqueConstraint("trial_id", "tick"),)

    id: Mapped[int] = mapped_column(BigIntPK, primary_key=True, autoincrement=True)
    trial_id: Mapped[str] = mapped_column(ForeignKey("trials.id", ondelete="CASCADE"))
    tick: Mapped[int] = mapped_column(Integer)
    payload: Mapped[dict[str, Any]] = mapped_column(JSONType)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    # The trial lease's epoch the row was written under (store/leases.py): who ticked it.
    lease_epoch: Mapped[int | None] = mapped_column(Integer, nullable=True)


class TrialLease(Base):
    """Which server instance runs a live trial (store/leases.py). `epoch` grows with every
    change of hands and fences every write of the trial's rows; `expires_at` is unix time."""

    __tablename__ = "trial_leases"

    trial_id: Mapped[str] = mapped_column(ForeignKey("trials.id", ondelete="CASCADE"), primary_key=True)
    owner: Mapped[str | None] = mapped_column(String(128), nullable=True)
    epoch: Mapped[int] = mapped_column(Integer, default=0)
    expires_at: Mapped[float] = mapped_column(Float, default=0.0)


class QuestionnaireAnswer(Base):
    """One answer to one item after one trial (tidy: a row per participant x trial x item)."""

    __tablename__ = "questionnaire_answers"
    __table_args__ = (UniqueConstraint("trial_id", "item_id"),)

    id: Mapped[int] = mapped_column(BigIntPK, primary_key=True, autoincrement=True)
    participant_id: Mapped[str] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), index=True)
    trial_id: Mapped[str] = mapped_column(ForeignKey("trials.id", ondelete="CASCADE"))
    item_id: Mapped[str] = mapped_column(String(64))
    value_number: Mapped[float | None] = mapped_column(Float, nullable=True)
    value_text: Mapped[str | None] = mapped_column(Text, nullable=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class AdminCredential(Base):
    """The generated admin token's hash (an env-provided token is never stored)."""

    __tablename__ = "admin_credentials"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    # A fixed "generated" key makes two servers racing at first start insert only one token.
    kind: Mapped[str] = mapped_column(String(20), unique=True)
    token_hash: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
