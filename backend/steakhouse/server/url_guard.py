"""Control characters in a URL (path or query, once percent-decoded) are refused at the edge.

The schemas' rule (schemas/text.py) covers bodies; a path parameter or query value reaches a
database lookup as well (`GET /api/admin/studies/a%00b` was a 500 on PostgreSQL, which stores no
NUL). In a query value every control character is refused, as in a body: a 422 naming the query.
In the path only NUL is: it is the one character a database text column cannot hold, so a lookup
would fail instead of finding nothing, and since no id or slug may contain it (they are refused
such characters when they are made) the answer is a 404 with the reason. Any other control
character in a path reaches its route, which finds nothing and answers as it documents. A
websocket with either is refused at the handshake.
"""

from __future__ import annotations

import json
from urllib.parse import unquote_plus

from starlette.types import ASGIApp, Receive, Scope, Send

from steakhouse.server.schemas.text import control_in


def url_problem(scope: Scope) -> dict[str, object] | None:
    """The problem with this request's URL (`loc` says path or query), or None when it has none."""
    char: str | None = "\x00" if "\x00" in scope.get("path", "") else None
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
            in_path = problem["loc"] == ["path"]
            # The shapes the routes document: a 404's detail is a sentence, a 422's a problem list.
            detail = f"not found: the path {problem['msg']}" if in_path else [problem]
            body = json.dumps({"detail": detail}).encode()
            await send(
                {
                    "type": "http.response.start",
                    "status": 404 if in_path else 422,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())],
                }
            )
            await send({"type": "http.response.body", "body": body})
