"""The measures of one trial or episode, computed once from its tick rows (pure).

The same function serves simulation (`EpisodeResult`), the server's stored trial metrics and the
exports, so a simulated episode and a participant's trial are measured the same way. Rows are
the tick core's rows (`Tick.to_row()`, plus whatever the server adds), as JSON objects or as
events.csv rows (strings): see sim/cells.py. Definitions (the shared measures contract):

- timesteps: ticks played (rows); completed: every order delivered at the last row;
  delivered / orders_left at the last row
- interruptions: ticks with `interrupt` true, i.e. where the human abandons or changes the
  subtask it pursues before finishing it; interruption_rate: interruptions per 100 timesteps
- redundant_actions: the human's non-stay actions taken while pursuing a subtask that was later
  abandoned (ended by an interrupt, not completed)
- human_actions / robot_actions: non-stay actions of each; actions: their sum (the paper's
  "total low-level actions")
- subtask_changes: ticks whose `human_subtask` differs from the last subtask the human pursued
- kb_gap_mean / kb_gap_max: the human's KB gap after each step
- robot_in_fov_ticks / robot_in_fov_fraction: ticks the robot stood in the human's FOV

A pursuit of a subtask runs from the first tick `human_subtask` names it to the tick its
`subtask_outcome` says it ended (done or failed: not abandoned), or to the next interrupt
(abandoned: its actions were redundant), or to a tick naming another subtask without an interrupt.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from steakhouse.domain.subtasks import Progress
from steakhouse.sim.cells import as_bool, as_float, as_int, as_text

STAY = "stay"
ENDED = frozenset((Progress.DONE.value, Progress.FAILED.value))


def _moved(value: Any) -> bool:
    label = as_text(value)
    return label is not None and label != STAY


def _round(value: float | None, digits: int = 6) -> float | None:
    return None if value is None else round(value, digits)


def trial_measures(rows: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """The measures above for one trial's rows (any order: sorted by tick here)."""
    ordered = sorted(rows, key=lambda r: int(as_float(r["tick"]) or 0))
    interruptions = redundant = human_actions = robot_actions = changes = in_fov = 0
    gaps: list[float] = []
    pursued: str | None = None  # the subtask being pursued
    pending = 0  # its non-stay human actions so far (redundant if it gets abandoned)
    last_named: str | None = None
    for row in ordered:
        moved = _moved(row.get("human_action"))
        human_actions += moved
        robot_actions += _moved(row.get("robot_action"))
        if as_bool(row.get("interrupt")):
            interruptions += 1
            redundant += pending
            pursued, pending = None, 0
        subtask = as_text(row.get("human_subtask"))
        if subtask != pursued:
            pursued, pending = subtask, 0
        if subtask is not None:
            pending += moved
            if last_named is not None and subtask != last_named:
                changes += 1
            last_named = subtask
            if as_text(row.get("subtask_outcome")) in ENDED:
                pursued, pending = None, 0
        gap = as_float(row.get("kb_gap"))
        if gap is not None:
            gaps.append(gap)
        in_fov += as_bool(row.get("robot_in_fov"))
    n = len(ordered)
    last = ordered[-1] if ordered else {}
    orders_left = as_int(last.get("orders_left"))
    return {
        "timesteps": n,
        "completed": bool(ordered) and orders_left == 0,
        "delivered": as_int(last.get("delivered")) or 0,
        "orders_left": orders_left,
        "interruptions": interruptions,
        "interruption_rate": _round(100.0 * interruptions / n) if n else None,
        "redundant_actions": redundant,
        "human_actions": human_actions,
        "robot_actions": robot_actions,
        "actions": human_actions + robot_actions,
        "subtask_changes": changes,
        "kb_gap_mean": _round(sum(gaps) / len(gaps)) if gaps else None,
        "kb_gap_max": int(max(gaps)) if gaps else None,
        "robot_in_fov_ticks": in_fov,
        "robot_in_fov_fraction": _round(in_fov / n) if n else None,
    }


__all__ = ["trial_measures"]
