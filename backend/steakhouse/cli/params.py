"""`KEY=VALUE` command-line values (planner `--param`, `--human-param`), read into typed values."""

from __future__ import annotations

import argparse
from typing import Any


def parse_param(text: str) -> tuple[str, Any]:
    """`key=value`, the value read as bool (true/false), int, float, or else kept as a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected key=value, got {text!r}")
    value: Any
    raw = raw.strip()
    if raw.lower() in ("true", "false"):
        value = raw.lower() == "true"
    else:
        for convert in (int, float, str):
            try:
                value = convert(raw)
                break
            except ValueError:
                continue
    return key, value
