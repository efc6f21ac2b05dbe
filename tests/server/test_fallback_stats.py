"""The planner pool's fallback counts and recent rate (for /healthz and the dashboard)."""

from __future__ import annotations

import pytest
from steakhouse.server.game.fallback_stats import FallbackStats


def test_totals_since_start_and_the_rate_over_the_last_window() -> None:
    stats = FallbackStats(window=4)
    assert stats.recent_rate is None
    assert stats.to_dict() == {"planner_decisions": 0, "planner_fallbacks": 0, "planner_fallback_rate": None}
    for missed in (True, True, False, False):
        stats.record(missed)
    assert stats.recent_rate == 0.5
    for _ in range(4):  # the two misses leave the window; the totals keep them
        stats.record(False)
    assert stats.recent_rate == 0.0
    stats.record(True)
    assert stats.recent_rate == 0.25
    assert stats.to_dict() == {"planner_decisions": 9, "planner_fallbacks": 3, "planner_fallback_rate": 0.25}


def test_the_window_must_hold_a_decision() -> None:
    with pytest.raises(ValueError, match="window must be at least 1"):
        FallbackStats(window=0)
