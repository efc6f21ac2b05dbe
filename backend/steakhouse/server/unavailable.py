"""503 while the database is unreachable: a clear answer instead of a 500 with a traceback.

Running trials do not need it (they tick from memory and write when it is back, see
game/lifecycle.py); every HTTP route does, so e.g. a new entry gets
`503 {"detail": "the database is unavailable; try again shortly"}` with `Retry-After`.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse
from sqlalchemy.exc import InterfaceError, OperationalError

log = logging.getLogger(__name__)

RETRY_AFTER_S = 5


async def _database_unavailable(request: Request, exc: Exception) -> JSONResponse:
    log.warning("%s %s: database unavailable: %s", request.method, request.url.path, str(exc).splitlines()[0])
    return JSONResponse(
        {"detail": "the database is unavailable; try again shortly"},
        status_code=503,
        headers={"Retry-After": str(RETRY_AFTER_S)},
    )


def install_database_unavailable(app: FastAPI) -> None:
    """Connection-level database errors (refused, dropped) become 503; other database errors
    (bad SQL, a constraint) stay the bugs they are."""
    for error in (OperationalError, InterfaceError):
        app.add_exception_handler(error, _database_unavailable)
