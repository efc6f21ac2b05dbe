"""A trial's running time and its pauses: the lifecycle's, never the clock-free runner's."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from steakhouse.store.types import utcnow


def now_iso() -> str:
    return utcnow().isoformat()


@dataclass
class RunClock:
    """A trial's running time (pauses excluded), on time.monotonic(); the runner has no clock.
    (uvloop's loop.time() has only millisecond resolution, and the planner workers' deadlines
    are on this clock too.)"""

    elapsed_s: float = 0.0
    since: float | None = None  # when it last started running; None while stopped

    def start(self, now: float) -> None:
        self.since = now

    def stop(self, now: float) -> None:
        self.read(now)
        self.since = None

    def read(self, now: float) -> float:
        if self.since is not None:
            self.elapsed_s += max(0.0, now - self.since)
            self.since = now
        return self.elapsed_s


@dataclass
class PauseLog:
    """Every pause of one trial, in one place: the one in progress, the ended ones (for the
    resume point and the metrics' pause log), and the ended ones not yet written on a row."""

    current: dict[str, Any] | None = None  # reason, started_at, tick
    ended: list[dict[str, Any]] = field(default_factory=list)
    unrecorded: list[dict[str, Any]] = field(default_factory=list)

    def begin(self, reason: str, tick: int) -> None:
        self.current = {"reason": reason, "started_at": now_iso(), "tick": tick}

    def end(self) -> None:
        """Record the pause that ends now (on the next row, in the resume point, the metrics)."""
        if self.current is None:
            return
        ended = now_iso()
        record = {**self.current, "ended_at": ended}
        started = self.current.get("started_at")
        record["seconds"] = (
            round((datetime.fromisoformat(ended) - datetime.fromisoformat(started)).total_seconds(), 3)
            if started
            else None
        )
        self.ended.append(record)
        self.unrecorded.append(record)
        self.current = None

    def take_unrecorded(self) -> list[dict[str, Any]]:
        taken, self.unrecorded = self.unrecorded, []
        return taken
