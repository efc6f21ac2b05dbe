"""Compact JSON text for the hot paths: every frame a socket sends and every tick row the
database stores (5 Hz for every live trial).

`fragment` encodes a value once, for a JSON column: a tick row waits in memory for its flush as
one bytes object, not a tree of dicts and lists for the garbage collector to walk again and
again, and the database write copies it as it is.

orjson writes the same JSON as `json.dumps(value, separators=(",", ":"))` for the values these
paths carry, about ten times faster (measured: a participant frame 8 µs against 60 µs); for a
value it cannot write (an int beyond 64 bits, a type it does not know) the standard library
writes it instead, so nothing that encoded before fails now. Two differences: a NaN or an
infinity becomes `null` (the standard library writes `NaN`, which is not JSON: browsers and
PostgreSQL refuse it), and a dataclass or a datetime goes to `default` as before rather than
orjson's own form.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import orjson

_OPTIONS = (
    orjson.OPT_NON_STR_KEYS  # {1: x} -> {"1": x}, as json.dumps does
    | orjson.OPT_SERIALIZE_NUMPY  # numpy scalars, which json.dumps takes as float subclasses
    | orjson.OPT_PASSTHROUGH_DATACLASS
    | orjson.OPT_PASSTHROUGH_DATETIME
)


def dumps(value: Any, *, default: Callable[[Any], Any] | None = None) -> str:
    """`value` as compact JSON text; TypeError/ValueError as json.dumps raises them."""
    try:
        return orjson.dumps(value, default=default, option=_OPTIONS).decode()
    except TypeError:
        return json.dumps(value, separators=(",", ":"), default=default)


def fragment(value: Any, *, default: Callable[[Any], Any] | None = None) -> orjson.Fragment:
    """`value` encoded now, for a JSON column or a larger document: `dumps` copies it verbatim."""
    return orjson.Fragment(dumps(value, default=default))
