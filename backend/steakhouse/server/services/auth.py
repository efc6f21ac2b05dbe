"""Bearer tokens: unguessable secrets handed out once, stored only as SHA-256 hashes.

Tokens carry 256 bits from `secrets`, so a plain SHA-256 is enough (no password stretching):
nobody can guess a preimage, and a leaked table holds no usable token.
"""

from __future__ import annotations

import hashlib
import hmac
import logging
import secrets
import sys

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from steakhouse.store import admin as admin_store
from steakhouse.store import participants as participant_store
from steakhouse.store import trials as trial_store
from steakhouse.store.models import Participant, Trial

log = logging.getLogger(__name__)


def new_token() -> str:
    return secrets.token_urlsafe(32)


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def token_matches(token: str, token_hash: str) -> bool:
    return hmac.compare_digest(hash_token(token), token_hash)


def participant_for_token(session: Session, *, token: str) -> Participant | None:
    return participant_store.participant_for_token(session, token_hash=hash_token(token))


def authorize_trial(session: Session, *, trial_id: str, token: str) -> Trial | None:
    """The trial if `token` belongs to its participant, else None (for the websocket route)."""
    participant = participant_for_token(session, token=token)
    if participant is None:
        return None
    return trial_store.get_trial_for_participant(session, trial_id=trial_id, participant_id=participant.id)


def ensure_admin_token(session: Session, *, env_token: str | None) -> str:
    """The hash admin requests are checked against.

    With STEAKHOUSE_ADMIN_TOKEN set, that token (its hash held in memory only). Otherwise the
    token generated at first start: generated and stored hashed once, printed once to stdout.
    """
    if env_token:
        return hash_token(env_token)
    stored = admin_store.generated_token_hash(session)
    if stored:
        return stored
    token = new_token()
    try:
        admin_store.store_generated_token_hash(session, token_hash=hash_token(token))
        session.commit()
    except IntegrityError:  # another server process generated one first: use theirs
        session.rollback()
        stored = admin_store.generated_token_hash(session)
        if stored is None:
            raise
        return stored
    print(
        "steakhouse: generated the admin token; it is shown only this once, keep it:\n"
        f"    {token}\n"
        "(set STEAKHOUSE_ADMIN_TOKEN to choose your own)",
        file=sys.stdout,
        flush=True,
    )
    log.info("admin token generated and stored hashed")
    return hash_token(token)
