"""Reading the cells of a stored tick row, whichever way it was stored.

A row is a JSON object from the events table (real booleans, numbers, lists) or a row of
events.csv (every cell a string: "True", "0.5", "", a JSON text). These parsers read both the
same way, so the measures, the replayer and the exports agree on every row. The one boolean
parser of the code base lives here.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

TRUE = frozenset(("1", "true", "t", "yes", "y"))
FALSE = frozenset(("0", "false", "f", "no", "n", ""))


def as_bool(value: Any) -> bool:
    """True for True, non-zero numbers and "1/true/t/yes/y" (any case); False for None, "" and
    "0/false/f/no/n"; any other text is an error (a corrupted cell must not read as False)."""
    if value is None:
        return False
    if isinstance(value, str):
        text = value.strip().lower()
        if text in TRUE:
            return True
        if text in FALSE:
            return False
        raise ValueError(f"not a boolean: {value!r}")
    return bool(value)


def as_float(value: Any) -> float | None:
    """A finite number, or None for an empty, missing or non-numeric cell."""
    if value is None or isinstance(value, bool) or (isinstance(value, str) and not value.strip()):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def as_int(value: Any) -> int | None:
    number = as_float(value)
    return None if number is None else int(number)


def as_text(value: Any) -> str | None:
    """The text of a cell, None when it is empty or missing."""
    if value is None:
        return None
    text = str(value)
    return text if text.strip() else None


def as_json(value: Any) -> Any:
    """A JSON value given as itself or as its text (a CSV cell); None for an empty cell."""
    if isinstance(value, str):
        return json.loads(value) if value.strip() else None
    return value


def as_records(value: Any) -> list[Mapping[str, Any]]:
    """A list of JSON objects, given as a list or as its JSON text; [] for anything else."""
    try:
        value = as_json(value)
    except json.JSONDecodeError:
        return []
    if isinstance(value, list):
        return [v for v in value if isinstance(v, Mapping)]
    return []
