"""Data access for the generated admin credential (its hash; the secret is never stored)."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from steakhouse.store.models import AdminCredential

GENERATED = "generated"


def generated_token_hash(session: Session) -> str | None:
    return session.scalars(select(AdminCredential.token_hash).where(AdminCredential.kind == GENERATED)).one_or_none()


def store_generated_token_hash(session: Session, *, token_hash: str) -> None:
    session.add(AdminCredential(kind=GENERATED, token_hash=token_hash))
    session.flush()
