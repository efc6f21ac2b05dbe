"""Request dependencies, as `Annotated` aliases the routes declare."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, HTTPException, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from steakhouse.server.ratelimit import RateLimiter, retry_after_header
from steakhouse.server.services.auth import participant_for_token, token_matches
from steakhouse.server.state import AppState
from steakhouse.store.models import Participant

_bearer = HTTPBearer(auto_error=False)
BearerDep = Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]


def get_state(request: Request) -> AppState:
    return request.app.state.steakhouse


StateDep = Annotated[AppState, Depends(get_state)]


def get_session(state: StateDep) -> Iterator[Session]:
    with state.db.session() as session:
        yield session


SessionDep = Annotated[Session, Depends(get_session)]


def _unauthorized(message: str) -> HTTPException:
    return HTTPException(status.HTTP_401_UNAUTHORIZED, detail=message, headers={"WWW-Authenticate": "Bearer"})


def get_current_participant(session: SessionDep, credentials: BearerDep) -> Participant:
    if credentials is None:
        raise _unauthorized("missing bearer token")
    participant = participant_for_token(session, token=credentials.credentials)
    if participant is None:
        raise _unauthorized("invalid token")
    return participant


CurrentParticipant = Annotated[Participant, Depends(get_current_participant)]


def require_admin(state: StateDep, credentials: BearerDep) -> None:
    if credentials is None:
        raise _unauthorized("missing admin token")
    if not token_matches(credentials.credentials, state.admin_token_hash):
        raise _unauthorized("invalid admin token")


# Routers for admin routes declare `dependencies=[Depends(require_admin)]`; a single route can
# take `_: AdminDep` instead.
AdminDep = Annotated[None, Depends(require_admin)]


def limit_entries(request: Request) -> None:
    """429 with Retry-After once this client address has used up its entry bucket."""
    limiter: RateLimiter | None = request.app.state.entry_limiter
    if limiter is None:
        return
    wait = limiter.take(request.client.host if request.client else "unknown")
    if wait > 0:
        raise HTTPException(
            status.HTTP_429_TOO_MANY_REQUESTS,
            detail="too many entries from this address; try again shortly",
            headers={"Retry-After": retry_after_header(wait)},
        )
