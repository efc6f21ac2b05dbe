"""How the app answers errors: 422 as a list of problems without the input, 405/OPTIONS with
every method of the path in `Allow`.

FastAPI's own 422 echoes the offending input (`input`, `ctx`): a 10 MB body came back whole.
Here a problem is only `{loc, msg, type}`, and strings that came from the request (dict keys in
`loc`) are cut short. Starlette's 405 names the methods of the first route whose path matched
(`Allow: GET` for a path that also has PUT); here `Allow` lists every route on the path.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from fastapi import FastAPI, HTTPException, Request, status
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from fastapi.routing import iter_route_contexts
from starlette.exceptions import HTTPException as StarletteHTTPException

from steakhouse.server.schemas.errors import Problem

# `loc` parts can be request text (a dict key), so they are cut short; messages are the
# server's own sentences (a study config problem quotes a line of the config at most).
_MAX_LOC = 80
_MAX_MSG = 500


def _short(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"


def problem(loc: Sequence[str | int], msg: str, type_: str) -> Problem:
    return Problem(
        loc=[_short(p, _MAX_LOC) if isinstance(p, str) else p for p in loc], msg=_short(msg, _MAX_MSG), type=type_
    )


def unprocessable(problems: Iterable[Problem]) -> HTTPException:
    """A 422 whose detail is the documented list of problems."""
    return HTTPException(status.HTTP_422_UNPROCESSABLE_CONTENT, detail=[p.model_dump() for p in problems])


def validation_problems(errors: Sequence[Mapping[str, Any]]) -> list[Problem]:
    return [
        problem(
            [p if isinstance(p, int) else str(p) for p in e.get("loc", ())],
            str(e.get("msg", "")),
            str(e.get("type", "")),
        )
        for e in errors
    ]


async def _request_validation_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, RequestValidationError)
    problems = validation_problems(exc.errors())
    return JSONResponse(
        {"detail": [p.model_dump() for p in problems]}, status_code=status.HTTP_422_UNPROCESSABLE_CONTENT
    )


def allowed_methods(app: FastAPI, path: str) -> list[str]:
    """Every method some route of the app answers on `path` (OPTIONS included: see below)."""
    methods = {"OPTIONS"}
    for route in iter_route_contexts(app.routes):
        regex = getattr(route, "path_regex", None)
        if route.methods and regex is not None and regex.match(path):
            methods |= route.methods
    return sorted(methods)


async def _http_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, StarletteHTTPException)
    if exc.status_code == status.HTTP_405_METHOD_NOT_ALLOWED:
        allow = ", ".join(allowed_methods(request.app, request.url.path))
        if request.method == "OPTIONS":  # the path exists: say what it takes
            return Response(status_code=status.HTTP_204_NO_CONTENT, headers={"Allow": allow})
        exc = StarletteHTTPException(
            exc.status_code, detail=exc.detail, headers={**(exc.headers or {}), "Allow": allow}
        )
    return await http_exception_handler(request, exc)


def install_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(RequestValidationError, _request_validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
