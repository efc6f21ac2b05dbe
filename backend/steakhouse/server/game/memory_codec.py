"""Planner memory <-> JSON, so a trial's resume point (trials.last_state) can hold it.

Memories are small frozen dataclasses of tuples, floats and strings (agents/base.py). They are
encoded with tags for tuples and dataclasses; decoding only rebuilds dataclasses defined in the
`steakhouse` package (never an arbitrary class named by the database), so a stored row cannot make
the server import or run anything else. Anything the codec cannot encode raises
`MemoryCodecError`; the caller then resumes with a fresh memory and records that it did.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from typing import Any

_TUPLE = "__tuple__"
_DATACLASS = "__dataclass__"
_ALLOWED_PREFIX = "steakhouse."


class MemoryCodecError(ValueError):
    pass


def encode(value: Any) -> Any:
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise MemoryCodecError(f"non-finite float {value!r}")
        return value
    if isinstance(value, tuple):
        return {_TUPLE: [encode(v) for v in value]}
    if isinstance(value, list):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value) or _TUPLE in value or _DATACLASS in value:
            raise MemoryCodecError("dict keys must be plain strings")
        return {k: encode(v) for k, v in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        cls = type(value)
        if not cls.__module__.startswith(_ALLOWED_PREFIX):
            raise MemoryCodecError(f"dataclass {cls.__qualname__} is not from the steakhouse package")
        fields = {f.name: encode(getattr(value, f.name)) for f in dataclasses.fields(value)}
        return {_DATACLASS: f"{cls.__module__}:{cls.__qualname__}", "fields": fields}
    # numpy scalars and the like: accept only what round-trips exactly as a Python number.
    item = getattr(value, "item", None)
    if callable(item):
        plain = item()
        if isinstance(plain, bool | int | float) and not isinstance(plain, type(value)):
            return encode(plain)
    raise MemoryCodecError(f"cannot encode {type(value).__name__}")


def _resolve(tag: str) -> type:
    module_name, _, qualname = tag.partition(":")
    if not module_name.startswith(_ALLOWED_PREFIX) or not qualname or "." in qualname:
        raise MemoryCodecError(f"refusing to rebuild {tag!r}")
    cls = getattr(importlib.import_module(module_name), qualname, None)
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise MemoryCodecError(f"{tag!r} is not a dataclass")
    return cls


def decode(value: Any) -> Any:
    if isinstance(value, list):
        return [decode(v) for v in value]
    if isinstance(value, dict):
        if _TUPLE in value:
            return tuple(decode(v) for v in value[_TUPLE])
        if _DATACLASS in value:
            cls = _resolve(str(value[_DATACLASS]))
            fields = {k: decode(v) for k, v in dict(value.get("fields", {})).items()}
            try:
                return cls(**fields)
            except TypeError as exc:
                raise MemoryCodecError(f"cannot rebuild {cls.__qualname__}: {exc}") from None
        return {k: decode(v) for k, v in value.items()}
    return value
