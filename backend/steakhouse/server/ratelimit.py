"""A token-bucket rate limit per client address, for the public entry route.

Each address has a bucket of `burst` entries that refills at `rate` per second; an entry takes
one, an empty bucket answers 429 with `Retry-After`. The defaults (Settings: entry_rate_per_s,
entry_burst) let a lab's bots, pilots and tests enter hundreds of participants from one address
at once, and stop a script from creating participants without end.

The address is the client uvicorn reports: the TCP peer's, or the `X-Forwarded-For` address
when the peer is one of `--forwarded-allow-ips` (default none); deploy/haproxy.cfg drops a
client's own header and sets it from the real peer. Buckets live in the process: with N
instances behind round-robin one address gets up to N times the rate.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(slots=True)
class _Bucket:
    tokens: float
    updated: float


class RateLimiter:
    """Token buckets by key. Thread-safe (sync routes run on worker threads)."""

    def __init__(
        self,
        *,
        rate: float,
        burst: int,
        max_keys: int = 100_000,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if rate <= 0 or burst < 1:
            raise ValueError("rate must be > 0 and burst >= 1")
        self.rate, self.burst, self.max_keys = rate, burst, max_keys
        self._clock = clock
        # Least recently used first: the front holds buckets that may have refilled completely.
        self._buckets: OrderedDict[str, _Bucket] = OrderedDict()
        self._lock = threading.Lock()

    def take(self, key: str) -> float:
        """Takes one token for `key`: 0.0 when allowed, else the seconds until one is free."""
        now = self._clock()
        with self._lock:
            self._forget_full(now)
            bucket = self._buckets.pop(key, None) or _Bucket(tokens=float(self.burst), updated=now)
            bucket.tokens = min(float(self.burst), bucket.tokens + (now - bucket.updated) * self.rate)
            bucket.updated = now
            self._buckets[key] = bucket
            if bucket.tokens >= 1.0:
                bucket.tokens -= 1.0
                return 0.0
            return (1.0 - bucket.tokens) / self.rate

    def __len__(self) -> int:
        return len(self._buckets)

    def _forget_full(self, now: float) -> None:
        """Drops buckets that have refilled (same as new), and the oldest beyond max_keys."""
        refill_s = self.burst / self.rate
        while self._buckets:
            key, oldest = next(iter(self._buckets.items()))
            if now - oldest.updated < refill_s and len(self._buckets) < self.max_keys:
                break
            del self._buckets[key]


def retry_after_header(wait_s: float) -> str:
    """`Retry-After` in whole seconds, never 0 for a refused request."""
    return str(max(1, math.ceil(wait_s)))
