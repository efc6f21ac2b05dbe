"""Control characters in a URL (path or query, once percent-decoded) are refused at the edge.

The schemas' rule (schemas/text.py) covers bodies; a path parameter or query value reaches a
database lookup as well (`GET /api/admin/studies/a%00b` was a 500 on PostgreSQL, which stores no
NUL), so the same rule is applied to the URL before any route runs. A path that holds one names
no resource there can be (every id and slug is refused such characters when it is made): 404,
with the reason, as the routes document. A query value that holds one: 422 naming the query. A
websocket: a refused handshake.
"""

from __future__ import annotations

import json
from urllib.parse import unquote_plus

from starlette.types import ASGIApp, Receive, Scope, Send

from steakhouse.server.schemas.text import control_in


def url_problem(scope: Scope) -> dict[str, object] | None:
    """The problem with this request's URL (`loc` says path or query), or None when it holds no
    control character."""
    char = control_in(scope.get("path", ""))
    where: list[str] = ["path"]
    if char is None:
        query = unquote_plus(scope.get("query_string", b"").decode("latin-1"))
        char, where = control_in(query), ["query"]
    if char is None:
        return None
    message = f"must not contain control characters (found U+{ord(char):04X})"
    return {"loc": where, "msg": message, "type": "value_error"}


class UrlGuardMiddleware:
    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        problem = url_problem(scope) if scope["type"] in ("http", "websocket") else None
        if problem is None:
            await self.app(scope, receive, send)
        elif scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": "control character in the URL"})
        else:
            body = json.dumps({"detail": [problem]}).encode()
            await send(
                {
                    "type": "http.response.start",
                    "status": 404 if problem["loc"] == ["path"] else 422,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())],
                }
            )
            await send({"type": "http.response.body", "body": body})
