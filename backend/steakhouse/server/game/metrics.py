"""Per-trial metrics of a live trial, computed from its stored event rows (pure).

Rows are plain mappings: the events-table payloads as the game loop wrote them, or rows read
back from events.csv (where every cell is a string: "True", "0.5", ""), so the exports can
recompute exactly what the server stored. The shared measures (timesteps, completed,
interruptions, interruption_rate, redundant_actions, actions, KB gap, robot in FOV, …) are
`steakhouse.sim.measures.trial_measures`, the function simulation uses too; added here is what
only a live trial has:

- end_reason: why the trial ended (last row)
- subtask_picks: subtasks the participant picked
- planner_ms_p50 / _p95: answered decisions, submit to answer; deadline_misses: decisions that
  were not answered in time (the robot made its fallback move)
- lateness_ms_p50 / _p99 / _max: how late each tick ran against its schedule
- pauses / paused_s: pauses (disconnects, restarts) that ended before a tick (its `pauses` list)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from steakhouse.sim.cells import as_bool, as_float, as_records, as_text
from steakhouse.sim.measures import trial_measures


def percentile(values: list[float], q: float) -> float | None:
    """Linear-interpolated percentile (numpy's default), None for no values."""
    if not values:
        return None
    ordered = sorted(values)
    pos = (len(ordered) - 1) * q / 100.0
    lo, hi = math.floor(pos), math.ceil(pos)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (pos - lo)


def _round(value: float | None, digits: int = 3) -> float | None:
    return None if value is None else round(value, digits)


def trial_metrics(rows: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    ordered = sorted(rows, key=lambda r: int(float(r["tick"])))
    planner: list[float] = []
    lateness: list[float] = []
    picks = misses = pauses = 0
    paused_s = 0.0
    for row in ordered:
        picks += as_text(row.get("subtask_picked")) is not None
        if as_bool(row.get("deadline_miss")):
            misses += 1
        else:
            ms = as_float(row.get("planner_ms"))
            if ms is not None:
                planner.append(ms)
        late = as_float(row.get("lateness_ms"))
        if late is not None:
            lateness.append(late)
        for pause in as_records(row.get("pauses")):
            pauses += 1
            paused_s += as_float(pause.get("seconds")) or 0.0
    last = ordered[-1] if ordered else {}
    return {
        **trial_measures(ordered),
        "end_reason": as_text(last.get("end_reason")),
        "subtask_picks": picks,
        "planner_ms_p50": _round(percentile(planner, 50)),
        "planner_ms_p95": _round(percentile(planner, 95)),
        "deadline_misses": misses,
        "lateness_ms_p50": _round(percentile(lateness, 50)),
        "lateness_ms_p99": _round(percentile(lateness, 99)),
        "lateness_ms_max": _round(max(lateness)) if lateness else None,
        "pauses": pauses,
        "paused_s": round(paused_s, 3),
    }


def participant_summary(metrics: Mapping[str, Any], *, orders: int) -> dict[str, Any]:
    """What the participant sees at trial end: their team's result, nothing about the planner."""
    return {
        "completed": bool(metrics.get("completed")),
        "delivered": int(metrics.get("delivered") or 0),
        "orders": orders,
        "timesteps": int(metrics.get("timesteps") or 0),
        "reason": metrics.get("end_reason"),
    }
