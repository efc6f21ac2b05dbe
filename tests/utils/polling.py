"""Wait for a condition instead of sleeping a guessed time: tests stay fast on a quiet machine and
correct on a loaded one."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def wait_for(read: Callable[[], T], ok: Callable[[T], bool], *, timeout: float = 20.0, every: float = 0.05) -> T:
    """Call `read` until `ok(value)` holds and return that value; AssertionError with the last
    value read when `timeout` seconds pass first."""
    deadline = time.monotonic() + timeout
    while True:
        value = read()
        if ok(value):
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not met within {timeout} s; last value: {value!r}")
        time.sleep(every)
