"""Frames: what the participant's socket and the admin live view receive each tick (pure).

The participant frame is masked on the server (docs/architecture.md frame contract): it lists exactly the
tiles the human's FOV shows, with what lies on them; station state only for visible stations;
the robot only when it stands on a visible tile. It never carries the planner's name, the
robot's plan or belief, or anything about a tile outside the FOV. The admin frame carries the
full truth for spectating.

`object` on a tile is a string or null: counter contents ("meat", "dish", ...) or a station's
state ("grill:cooking 4/10", "grill:ready", "board:onion 1/2", "board:garnish",
"sink:dirty 1/2", "sink:clean"). Visible grills, boards and sinks also carry `station`, a dict
with `kind`, `status` and progress numbers, so a client need not parse the string.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos
from steakhouse.domain.state import AgentState, WorldState
from steakhouse.domain.subtasks import available
from steakhouse.perception.fov import FovTable
from steakhouse.perception.knowledge import world_dict

_STATION_KINDS = {tiles.GRILL: "grill", tiles.BOARD: "board", tiles.SINK: "sink"}
TileTable = dict[Pos, tuple[str, str | None, int]]  # pos -> (tile, station kind or None, index)


@lru_cache(maxsize=64)
def _tile_table(layout: Layout) -> TileTable:
    """Per position of the grid: its tile, its station kind (None if it is not a grill, board or
    sink) and its index among that kind's stations. A frame looks up tens of tiles every tick
    of every trial; the layout never changes, so this is worked out once."""
    table: TileTable = {}
    for y in range(layout.height):
        for x in range(layout.width):
            ch = layout.tile((x, y))
            kind = _STATION_KINDS.get(ch)
            table[(x, y)] = (ch, kind, layout.positions(ch).index((x, y)) if kind else -1)
    return table


def _tile_info(layout: Layout, pos: Pos, table: TileTable | None = None) -> tuple[str, str | None, int]:
    # Callers with many tiles pass the table: the cache lookup hashes the whole Layout.
    found = (table if table is not None else _tile_table(layout)).get(pos)
    return found if found is not None else (layout.tile(pos), None, -1)  # off the grid


def station_state(layout: Layout, state: WorldState, pos: Pos) -> dict[str, Any] | None:
    """The state of the grill, board or sink at `pos` (None for other tiles)."""
    _, kind, i = _tile_info(layout, pos)
    if kind is None:
        return None
    return _station(layout, state, kind, i)


def _station(layout: Layout, state: WorldState, kind: str, i: int) -> dict[str, Any]:
    if kind == "grill":
        cooked, total = state.grills[i], layout.cook_time
        status = "empty" if cooked is None else ("ready" if cooked >= total else "cooking")
    elif kind == "board":
        cooked, total = state.boards[i], layout.chop_time
        status = "empty" if cooked is None else ("garnish" if cooked >= total else "onion")
    else:
        cooked, total = state.sinks[i], layout.wash_time
        status = "empty" if cooked is None else ("clean" if cooked >= total else "dirty")
    return {"kind": kind, "status": status, "progress": cooked, "total": total}


def station_object(station: dict[str, Any]) -> str | None:
    """The one-string form of a station's state for the contract's `object` field."""
    status = station["status"]
    if status == "empty":
        return None
    if status in ("cooking", "onion", "dirty"):
        return f"{station['kind']}:{status} {station['progress']}/{station['total']}"
    return f"{station['kind']}:{status}"


def tile_entry(layout: Layout, state: WorldState, pos: Pos, table: TileTable | None = None) -> dict[str, Any]:
    ch, kind, i = _tile_info(layout, pos, table)
    entry: dict[str, Any] = {"pos": [pos[0], pos[1]], "tile": ch, "object": None}
    if kind is not None:
        station = _station(layout, state, kind, i)
        entry["object"] = station_object(station)
        entry["station"] = station
    else:
        entry["object"] = state.counter_at(pos)
    return entry


def agent_entry(agent: AgentState, subtask: str | None) -> dict[str, Any]:
    return {"pos": list(agent.pos), "facing": list(agent.facing), "holding": agent.holding, "subtask": subtask}


def visible_tiles(fov: FovTable, state: WorldState) -> list[Pos]:
    """The human's FOV at this state, in reading order (row by row)."""
    human = state.human
    return list(fov.ordered(human.pos, human.facing))


def participant_frame(
    layout: Layout,
    fov: FovTable,
    state: WorldState,
    *,
    human_subtask: str | None,
    status: str,
    human_action: str | None = None,
    ticks_left: int | None = None,
    time_left_s: float | None = None,
    offered: list[str] | None = None,
    feedback: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The masked frame for the participant's socket (docs/architecture.md frame contract).

    `offered`: the subtasks for the buttons (perception/task_offer.py, from the participant's KB;
    by what they hold when not given). `feedback`: on the frame of the tick a chosen task failed
    on arrival, `{"subtask", "message"}` saying what the participant now sees there.

    `human_action` is the participant's own action of the step that led here (None before the
    first step): what they did is theirs to know, and a client that keeps its own KB needs it
    (its own interact makes a station's state known at once).
    """
    shown = visible_tiles(fov, state)
    in_view = set(shown)
    table = _tile_table(layout)
    robot = state.robot
    frame: dict[str, Any] = {
        "type": "frame",
        "tick": state.tick,
        "status": status,
        "width": layout.width,
        "height": layout.height,
        "human": agent_entry(state.human, human_subtask),
        # The robot's plan is never shown: `subtask` stays null even when the robot is in view.
        "robot": agent_entry(robot, None) if robot.pos in in_view else None,
        "visible": [tile_entry(layout, state, p, table) for p in shown],
        "orders_left": state.orders_left,
        "delivered": state.delivered,
        "subtasks": available(state.human.holding) if offered is None else offered,
        "human_action": human_action,
    }
    if ticks_left is not None:
        frame["ticks_left"] = ticks_left
    if time_left_s is not None:
        frame["time_left_s"] = round(time_left_s, 1)
    if feedback is not None:
        frame["feedback"] = feedback
    return frame


def admin_frame(
    layout: Layout,
    fov: FovTable,
    state: WorldState,
    *,
    trial_id: str,
    status: str,
    planner: str,
    human_subtask: str | None,
    robot_subtask: str | None,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The full state for the admin live view: every tile, both agents, the participant's FOV."""
    every = [(x, y) for y in range(layout.height) for x in range(layout.width)]
    table = _tile_table(layout)
    frame: dict[str, Any] = {
        "type": "admin_frame",
        "trial_id": trial_id,
        "tick": state.tick,
        "status": status,
        "width": layout.width,
        "height": layout.height,
        "grid": list(layout.grid),
        "planner": planner,
        "human": agent_entry(state.human, human_subtask),
        "robot": agent_entry(state.robot, robot_subtask),
        "tiles": [tile_entry(layout, state, p, table) for p in every if layout.tile(p) != tiles.FLOOR],
        "fov": [list(p) for p in visible_tiles(fov, state)],
        "orders_left": state.orders_left,
        "delivered": state.delivered,
        "state": state.to_dict(),
        "truth": world_dict(layout, state),  # the KB overlay's truth column, as the engine computes it
    }
    if extra:
        frame.update(extra)
    return frame
