"""How often this instance's robots made their fallback move: the planner pool's deadline
misses over every live trial's ticks (the same `deadline_miss` as the tick rows and the trial
metrics), for /healthz and the dashboard.

The recent rate is over the last `window` decisions, so a loaded machine shows up (and clears)
within seconds at a few trials' 5 Hz; the totals are since the instance started.
"""

from __future__ import annotations

from collections import deque
from typing import Any

WINDOW = 1000  # decisions: 200 s of one trial at 5 Hz, 4 s of 50 trials


class FallbackStats:
    def __init__(self, window: int = WINDOW) -> None:
        if window < 1:
            raise ValueError(f"window must be at least 1, got {window}")
        self.decisions = 0
        self.fallbacks = 0
        self._recent: deque[bool] = deque(maxlen=window)
        self._recent_fallbacks = 0

    def record(self, missed: bool) -> None:
        """One tick's robot move: `missed` when it was the fallback (no answer by the deadline)."""
        if len(self._recent) == self._recent.maxlen and self._recent[0]:
            self._recent_fallbacks -= 1
        self._recent.append(missed)
        self._recent_fallbacks += missed
        self.decisions += 1
        self.fallbacks += missed

    @property
    def recent_rate(self) -> float | None:
        """Fallbacks per decision over the last `window` decisions (None before the first)."""
        return self._recent_fallbacks / len(self._recent) if self._recent else None

    def to_dict(self) -> dict[str, Any]:
        rate = self.recent_rate
        return {
            "planner_decisions": self.decisions,
            "planner_fallbacks": self.fallbacks,
            "planner_fallback_rate": None if rate is None else round(rate, 4),
        }
