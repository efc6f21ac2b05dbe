"""Error bodies, as every route documents them in OpenAPI.

Every error answers `{"detail": ...}`: a sentence for 400/401/403/404/409/413/429, and for 422 a
list of problems `{loc, msg, type}` (where, what, a stable code). A 422 never carries the
input back: not the offending value, not pydantic's `input`/`ctx`.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field


class ErrorPublic(BaseModel):
    detail: str = Field(description="what went wrong, for a person")


class Problem(BaseModel):
    loc: list[str | int] = Field(description='where: ["body", "external_ids", "PROLIFIC_PID"], ["query", "dv"], …')
    msg: str
    type: str = Field(description="a stable code: pydantic's error type, or e.g. study_config")


class ValidationErrorPublic(BaseModel):
    detail: list[Problem]


_DESCRIPTIONS: dict[int, str] = {
    400: "the body is not JSON text at all (e.g. not UTF-8); malformed JSON is a 422",
    401: "missing or invalid bearer token",
    403: "the token belongs to someone else",
    404: "no such resource (or not this participant's)",
    409: "conflicts with what is stored (see detail)",
    413: "request body over this route's limit (answered before the body is read)",
    422: "invalid request: every problem listed, the input is not echoed",
    429: "too many entries from this address: wait `Retry-After` seconds",
}


def error_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """The `responses=` entry of a route that can answer these error codes."""
    responses: dict[int | str, dict[str, Any]] = {}
    for code in codes:
        responses[code] = {
            "model": ValidationErrorPublic if code == 422 else ErrorPublic,
            "description": _DESCRIPTIONS[code],
        }
        if code == 429:
            responses[code]["headers"] = {
                "Retry-After": {"description": "seconds until an entry is allowed again", "schema": {"type": "integer"}}
            }
    return responses
