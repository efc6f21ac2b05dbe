"""Field types shared by request bodies."""

from __future__ import annotations

from typing import Annotated

from pydantic import BeforeValidator


def _json_integer(value: object) -> object:
    # pydantic's lax int takes true/false and "5"; JSON Schema's integer does not (it does take
    # 5.0, which lax mode keeps). Strict mode would refuse 5.0, so only these two are turned away.
    if isinstance(value, bool | str):
        raise ValueError("must be a JSON integer")
    return value


JsonInt = Annotated[int, BeforeValidator(_json_integer)]
