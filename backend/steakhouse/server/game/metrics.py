"""Per-trial metrics computed from the per-tick event rows (pure).

Rows are plain mappings: the events-table payloads as the game loop wrote them, or rows read
back from events.csv (where every cell is a string: "True", "0.5", ""), so the exports can
recompute exactly what the server stored. Definitions:

- timesteps: ticks played; completed: every order delivered; delivered / orders_left at the end
- interruptions: ticks whose human action was a direct (interrupt) action
- subtask_picks: subtasks the participant picked; subtask_changes: ticks where the subtask
  driving the human differs from the last one that drove it (the simulator's definition)
- kb_gap_mean / kb_gap_max: the human's KB gap after each step
- robot_in_fov_ticks / robot_in_fov_fraction: ticks the robot stood in the human's FOV
- planner_ms_p50 / _p95: answered decisions, submit to answer; deadline_misses: decisions that
  were not answered in time (the robot made its fallback move)
- lateness_ms_p50 / _p99 / _max: how late each tick ran against its schedule
- pauses / paused_s: pauses (disconnects, restarts) that ended before a tick (its `pauses` list)
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from typing import Any


def as_bool(value: Any) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "yes", "t")
    return bool(value)


def as_float(value: Any) -> float | None:
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def as_text(value: Any) -> str | None:
    if value is None:
        return None
    text = str(value)
    return text if text.strip() else None


def as_records(value: Any) -> list[Mapping[str, Any]]:
    """A list of JSON objects, given as a list or as its JSON text (a CSV cell)."""
    if isinstance(value, str) and value.strip().startswith("["):
        try:
            value = json.loads(value)
        except json.JSONDecodeError:
            return []
    if isinstance(value, list):
        return [v for v in value if isinstance(v, Mapping)]
    return []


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
    gaps: list[float] = []
    planner: list[float] = []
    lateness: list[float] = []
    interruptions = picks = changes = misses = in_fov = 0
    last_subtask: str | None = None
    pauses = 0
    paused_s = 0.0
    for row in ordered:
        interruptions += as_bool(row.get("interrupt"))
        picks += as_text(row.get("subtask_picked")) is not None
        subtask = as_text(row.get("subtask"))
        if subtask is not None:
            if last_subtask is not None and subtask != last_subtask:
                changes += 1
            last_subtask = subtask
        gap = as_float(row.get("kb_gap"))
        if gap is not None:
            gaps.append(gap)
        in_fov += as_bool(row.get("robot_in_fov"))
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
    n = len(ordered)
    last = ordered[-1] if ordered else {}
    orders_left = as_float(last.get("orders_left"))
    delivered = as_float(last.get("delivered"))
    return {
        "timesteps": n,
        "completed": bool(ordered) and orders_left == 0,
        "delivered": int(delivered) if delivered is not None else 0,
        "orders_left": int(orders_left) if orders_left is not None else None,
        "end_reason": as_text(last.get("end_reason")),
        "interruptions": interruptions,
        "subtask_picks": picks,
        "subtask_changes": changes,
        "kb_gap_mean": _round(sum(gaps) / len(gaps), 6) if gaps else None,
        "kb_gap_max": int(max(gaps)) if gaps else None,
        "robot_in_fov_ticks": in_fov,
        "robot_in_fov_fraction": _round(in_fov / n, 6) if n else None,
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
