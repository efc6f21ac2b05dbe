"""Overcooked-AI `.layout` files to Steakhouse layout TOML (`steakhouse layout import`).

A steak kitchen converts as it is. A soup kitchen (Overcooked-AI's onion/tomato soup: pots, no
meat, sink or chopping board) is refused with a message saying so, unless `map_soup`, which
applies a fixed, documented mapping (docs/layouts.md) and reports every tile it changed:

- the pot `P` becomes the grill (the same character in both games);
- a tomato dispenser `T` becomes the meat dispenser; without one, the last onion dispenser in
  reading order does (the others stay onion dispensers);
- a missing chopping board, then a missing sink, take the first counters in reading order that
  an agent can reach (a counter next to a reachable floor tile).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from steakhouse.domain import tiles
from steakhouse.domain.layout import (
    NEIGHBOURS,
    OVERCOOKED_KEYS,
    Layout,
    LayoutError,
    LayoutProblem,
    Pos,
    overcooked_fields,
    parse_layout,
)

TOMATO_DISPENSER = "T"  # Overcooked-AI's; no Steakhouse counterpart
SOUP_POT = "P"
_NAME = re.compile(r"[A-Za-z0-9_-]+")


@dataclass(frozen=True)
class Imported:
    layout: Layout
    mapped: tuple[str, ...]  # one line per tile the soup mapping changed
    ignored_keys: tuple[str, ...]  # .layout keys with no Steakhouse counterpart


def import_layout(path: Path, *, map_soup: bool = False) -> Imported:
    """Read an Overcooked-AI `.layout` file and build the Steakhouse layout (raises LayoutError)."""
    source = str(path)
    if path.suffix != ".layout":
        raise LayoutError([LayoutProblem(source, "not an Overcooked-AI .layout file")])
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise LayoutError([LayoutProblem(source, f"cannot read file: {exc.strerror or exc}")]) from exc
    if not _NAME.fullmatch(path.stem):
        raise LayoutError(
            [LayoutProblem(source, "the file name (the layout's name) may hold only letters, digits, _ and -")]
        )
    converted, raw = overcooked_fields(text, source)
    converted["description"] = f"imported from the Overcooked-AI layout {path.name}"
    mapped: list[str] = []
    grid = converted.get("grid")
    if isinstance(grid, str):
        rows = [r.rstrip() for r in grid.strip("\n").split("\n")]
        if _is_soup(rows):
            if not map_soup:
                raise LayoutError([LayoutProblem(source, _soup_refusal(rows))])
            rows, mapped = map_soup_kitchen(rows, source)
            converted["grid"] = "\n".join(rows)
    layout = parse_layout(converted, source)
    ignored = tuple(sorted(str(k) for k in raw if k not in OVERCOOKED_KEYS))
    return Imported(layout=layout, mapped=tuple(mapped), ignored_keys=ignored)


def _is_soup(rows: list[str]) -> bool:
    present = {ch for row in rows for ch in row}
    lacks = {tiles.MEAT_DISPENSER, tiles.BOARD, tiles.SINK} - present
    return TOMATO_DISPENSER in present or bool(lacks)


def _soup_refusal(rows: list[str]) -> str:
    present = {ch for row in rows for ch in row}
    missing = [tiles.STATION_NAMES[ch] for ch in (tiles.MEAT_DISPENSER, tiles.SINK, tiles.BOARD) if ch not in present]
    what = f"no {', '.join(missing)}" if missing else "a tomato dispenser 'T'"
    return (
        f"an Overcooked-AI soup kitchen ({what}): a steak kitchen needs a meat dispenser, a sink and a "
        "chopping board; --map-soup maps it (pot -> grill, tomato or the last onion dispenser -> meat "
        "dispenser, reachable counters -> board and sink; see docs/layouts.md)"
    )


def map_soup_kitchen(rows: list[str], source: str) -> tuple[list[str], list[str]]:
    """The soup mapping of the module docstring on a grid's rows; the rows and what changed."""
    cells = [list(row) for row in rows]
    mapped: list[str] = []

    def put(pos: Pos, ch: str, why: str) -> None:
        x, y = pos
        mapped.append(f"row {y + 1} col {x + 1}: {why} -> {tiles.STATION_NAMES[ch]} ('{ch}')")
        cells[y][x] = ch

    def where(ch: str) -> list[Pos]:
        return [(x, y) for y, row in enumerate(cells) for x, c in enumerate(row) if c == ch]

    for pos in where(SOUP_POT):
        mapped.append(f"row {pos[1] + 1} col {pos[0] + 1}: pot -> grill ('{tiles.GRILL}')")
    if not where(tiles.MEAT_DISPENSER):
        tomatoes = where(TOMATO_DISPENSER)
        onions = where(tiles.ONION_DISPENSER)
        if tomatoes:
            for pos in tomatoes:
                put(pos, tiles.MEAT_DISPENSER, "tomato dispenser")
        elif len(onions) >= 2:
            put(onions[-1], tiles.MEAT_DISPENSER, "onion dispenser")
        else:
            raise LayoutError(
                [
                    LayoutProblem(
                        source,
                        "--map-soup: no tomato dispenser and fewer than two onion dispensers: "
                        "none to make the meat dispenser",
                    )
                ]
            )
    else:  # a tomato dispenser beside a meat dispenser is one more meat source
        for pos in where(TOMATO_DISPENSER):
            put(pos, tiles.MEAT_DISPENSER, "tomato dispenser")
    for station in (tiles.BOARD, tiles.SINK):
        if where(station):
            continue
        free = _reachable_counters(cells)
        if not free:
            raise LayoutError(
                [LayoutProblem(source, f"--map-soup: no reachable counter left for the {tiles.STATION_NAMES[station]}")]
            )
        put(free[0], station, "counter")
    return ["".join(row) for row in cells], mapped


def _reachable_counters(cells: list[list[str]]) -> list[Pos]:
    """Counters next to floor that an agent's start reaches, in reading order."""
    h = len(cells)
    walkable = {(x, y) for y, row in enumerate(cells) for x, c in enumerate(row) if c in tiles.WALKABLE}
    starts = [p for p in walkable if cells[p[1]][p[0]] in (tiles.HUMAN_START, tiles.ROBOT_START)]
    seen = set(starts)
    stack = list(starts)
    while stack:
        x, y = stack.pop()
        for dx, dy in NEIGHBOURS:
            nxt = (x + dx, y + dy)
            if nxt in walkable and nxt not in seen:
                seen.add(nxt)
                stack.append(nxt)
    out = []
    for y in range(h):
        for x, c in enumerate(cells[y]):
            if c == tiles.COUNTER and any((x + dx, y + dy) in seen for dx, dy in NEIGHBOURS):
                out.append((x, y))
    return out


def describe(imported: Imported) -> list[str]:
    """What the import did, a line each, for stderr."""
    lay = imported.layout
    lines = [f"layout {lay.name!r}: {lay.width}x{lay.height}, {lay.orders} orders"]
    lines += [f"mapped: {line}" for line in imported.mapped]
    if imported.ignored_keys:
        lines.append(f"ignored (no Steakhouse counterpart): {', '.join(imported.ignored_keys)}")
    return lines
