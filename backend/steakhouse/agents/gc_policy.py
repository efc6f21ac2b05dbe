"""Garbage-collector thresholds for a process that plans (the server's planner workers, the
planner benchmark).

The planners' memos (rollout steps, action plans, KB updates, abstract values) hold hundreds of
thousands of small tuples and states, and a decision allocates tens of thousands more, none of
them in reference cycles (they are freed by reference counting). With CPython's default
thresholds (700, 10, 10) the collector runs every few hundred allocations and every hundred
young collections traverses the whole memo, which measured 10-12 % of a decision's CPU and
lengthened its slowest decisions most (p95). Collecting a hundred times less often costs a few
MB at most and never changes a decision.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

PLANNER_GC_THRESHOLDS = (50_000, 20, 20)


def tune_gc_for_planning() -> None:
    gc.set_threshold(*PLANNER_GC_THRESHOLDS)


@contextmanager
def planning_gc() -> Iterator[None]:
    """The planners' thresholds while the block runs (episodes played in the caller's own
    process), then the caller's own again."""
    before = gc.get_threshold()
    tune_gc_for_planning()
    try:
        yield
    finally:
        gc.set_threshold(*before)
