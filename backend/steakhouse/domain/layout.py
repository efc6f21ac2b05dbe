"""Layouts: loading, validation and the static facts of a kitchen.

A layout is a TOML file (see layouts/ and docs/architecture.md) or an Overcooked-AI `.layout` dict literal.
Validation collects every problem with file, row and column, so a researcher fixes a file in one
pass instead of one error at a time.
"""

from __future__ import annotations

import ast
import tomllib
from collections import deque
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from steakhouse.domain import tiles
from steakhouse.domain.kitchen_gen import FAMILY as GENERATED_FAMILY
from steakhouse.domain.kitchen_gen import generate_grid, generated_name
from steakhouse.repo import layout_dirs

Pos = tuple[int, int]  # (x, y): x = column, y = row, y grows downward

DEFAULTS: dict[str, int] = {"orders": 4, "cook_time": 10, "chop_time": 2, "wash_time": 2, "horizon": 400}
_ALLOWED_KEYS = frozenset({"name", "family", "description", "grid", "sim_set", *DEFAULTS})
REQUIRED_STATIONS = tiles.REQUIRED_STATIONS
NEIGHBOURS: tuple[Pos, ...] = tiles.NEIGHBOURS
LAYOUT_SUFFIXES = (".toml", ".layout")


@dataclass(frozen=True)
class LayoutProblem:
    file: str
    message: str
    row: int | None = None  # 1-based, counted within the grid
    col: int | None = None  # 1-based

    def __str__(self) -> str:
        where = self.file
        if self.row is not None:
            where += f":row {self.row}"
            if self.col is not None:
                where += f":col {self.col}"
        return f"{where}: {self.message}"


class LayoutError(ValueError):
    def __init__(self, problems: list[LayoutProblem]) -> None:
        self.problems = problems
        super().__init__("\n".join(str(p) for p in problems))


@dataclass(frozen=True)
class Layout:
    """The static kitchen: grid, station positions and the task parameters."""

    name: str
    family: str
    grid: tuple[str, ...]  # starts replaced by floor
    human_start: Pos
    robot_start: Pos
    orders: int = 4
    cook_time: int = 10
    chop_time: int = 2
    wash_time: int = 2
    horizon: int = 400
    sim_set: bool = False
    description: str = ""
    stations: dict[str, tuple[Pos, ...]] = field(default_factory=dict, compare=False, hash=False)

    @property
    def width(self) -> int:
        return len(self.grid[0])

    @property
    def height(self) -> int:
        return len(self.grid)

    @cached_property
    def _tiles(self) -> dict[Pos, str]:
        return {(x, y): ch for y, row in enumerate(self.grid) for x, ch in enumerate(row)}

    @cached_property
    def _floor_set(self) -> frozenset[Pos]:
        return frozenset(p for p, ch in self._tiles.items() if ch == tiles.FLOOR)

    def tile(self, pos: Pos) -> str:
        return self._tiles.get(pos, tiles.COUNTER)  # off the map counts as a wall

    def walkable(self, pos: Pos) -> bool:
        return pos in self._floor_set  # hot: called for every move of every rollout

    def positions(self, char: str) -> tuple[Pos, ...]:
        return self.stations.get(char, ())

    @property
    def counters(self) -> tuple[Pos, ...]:
        return self.stations.get(tiles.COUNTER, ())

    @property
    def floor(self) -> tuple[Pos, ...]:
        return self.stations.get(tiles.FLOOR, ())

    def to_dict(self) -> dict[str, Any]:
        """Public, JSON-ready description (the grid keeps the starts, as in the file)."""
        rows = [list(r) for r in self.grid]
        for pos, ch in ((self.human_start, tiles.HUMAN_START), (self.robot_start, tiles.ROBOT_START)):
            rows[pos[1]][pos[0]] = ch
        return {
            "name": self.name,
            "family": self.family,
            "description": self.description,
            "width": self.width,
            "height": self.height,
            "grid": ["".join(r) for r in rows],
            "orders": self.orders,
            "cook_time": self.cook_time,
            "chop_time": self.chop_time,
            "wash_time": self.wash_time,
            "horizon": self.horizon,
            "sim_set": self.sim_set,
        }


def _reachable(grid: list[str], start: Pos) -> set[Pos]:
    """Floor tiles reachable from start (moving only across floor)."""
    h, w = len(grid), len(grid[0])
    seen = {start}
    queue = deque([start])
    while queue:
        x, y = queue.popleft()
        for dx, dy in NEIGHBOURS:
            nx, ny = x + dx, y + dy
            if 0 <= ny < h and 0 <= nx < w and (nx, ny) not in seen and grid[ny][nx] in tiles.WALKABLE:
                seen.add((nx, ny))
                queue.append((nx, ny))
    return seen


def parse_layout(data: dict[str, Any], source: str = "<layout>") -> Layout:
    """Validate a layout mapping (from TOML or a .layout dict) and build a Layout."""
    problems: list[LayoutProblem] = []

    def fail(message: str, row: int | None = None, col: int | None = None) -> None:
        problems.append(LayoutProblem(source, message, row, col))

    for key in sorted(set(data) - _ALLOWED_KEYS):
        fail(f"unknown key {key!r} (allowed: {', '.join(sorted(_ALLOWED_KEYS))})")
    name = data.get("name") or Path(source).stem
    if not isinstance(name, str):
        fail("'name' must be a string")
        name = Path(source).stem
    params: dict[str, int] = {}
    for key, default in DEFAULTS.items():
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            fail(f"'{key}' must be a positive integer, got {value!r}")
            value = default
        params[key] = value
    # A quoted "false" would be truthy and silently put a kitchen into the simulation set.
    if not isinstance(data.get("sim_set", False), bool):
        fail(f"'sim_set' must be true or false, got {data['sim_set']!r}")
    for key in ("family", "description"):
        if key in data and not isinstance(data[key], str):
            fail(f"'{key}' must be a string, got {data[key]!r}")
    raw = data.get("grid")
    if not isinstance(raw, str) or not raw.strip():
        fail("'grid' must be a non-empty multi-line string")
        raise LayoutError(problems)
    # Trailing spaces in the original maps are padding, not floor: a kitchen is closed by counters.
    rows = [r.rstrip() for r in raw.strip("\n").split("\n")]
    while rows and not rows[-1]:
        rows.pop()
    width = len(rows[0]) if rows else 0
    for y, row in enumerate(rows, start=1):
        if len(row) != width:
            fail(f"ragged row: {len(row)} characters, the first row has {width}", y)
        for x, ch in enumerate(row, start=1):
            if ch not in tiles.KNOWN_CHARS:
                fail(f"unknown character {ch!r}", y, x)
    starts: dict[str, list[Pos]] = {tiles.HUMAN_START: [], tiles.ROBOT_START: []}
    for y, row in enumerate(rows):
        for x, ch in enumerate(row):
            if ch in starts:
                starts[ch].append((x, y))
    for ch, who in ((tiles.HUMAN_START, "human"), (tiles.ROBOT_START, "robot")):
        found = starts[ch]
        if not found:
            fail(f"missing {who} start '{ch}'")
        for pos in found[1:]:
            fail(f"duplicate {who} start '{ch}'", pos[1] + 1, pos[0] + 1)
    present = {ch for row in rows for ch in row}
    for ch in REQUIRED_STATIONS:
        if ch not in present:
            fail(f"missing station: {tiles.STATION_NAMES[ch]} ('{ch}')")
    if problems:
        raise LayoutError(problems)

    grid = [r.replace(tiles.HUMAN_START, tiles.FLOOR).replace(tiles.ROBOT_START, tiles.FLOOR) for r in rows]
    # Outer border must be closed: an agent on an edge floor tile could walk off the map.
    h = len(grid)
    for y, row in enumerate(grid):
        for x, ch in enumerate(row):
            if ch == tiles.FLOOR and (x in (0, width - 1) or y in (0, h - 1)):
                fail("floor on the border: the kitchen must be closed by counters or stations", y + 1, x + 1)
    human, robot = starts[tiles.HUMAN_START][0], starts[tiles.ROBOT_START][0]
    reach = {"human": _reachable(grid, human), "robot": _reachable(grid, robot)}
    for y, row in enumerate(grid):
        for x, ch in enumerate(row):
            if ch not in tiles.STATIONS:
                continue
            adjacent = {(x + dx, y + dy) for dx, dy in NEIGHBOURS}
            if not any(adjacent & r for r in reach.values()):
                fail(f"{tiles.STATION_NAMES[ch]} ('{ch}') cannot be reached by any agent", y + 1, x + 1)
    if problems:
        raise LayoutError(problems)

    stations: dict[str, list[Pos]] = {}
    for y, row in enumerate(grid):
        for x, ch in enumerate(row):
            stations.setdefault(ch, []).append((x, y))
    family = data.get("family", "custom")
    return Layout(
        name=name,
        family=str(family),
        grid=tuple(grid),
        human_start=human,
        robot_start=robot,
        sim_set=bool(data.get("sim_set", False)),
        description=str(data.get("description", "")),
        stations={ch: tuple(ps) for ch, ps in stations.items()},
        **params,
    )


def load_layout(path: str | Path) -> Layout:
    """Load a layout TOML file, or an Overcooked-AI `.layout` dict literal (parsed safely)."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise LayoutError([LayoutProblem(source, f"cannot read file: {exc.strerror or exc}")]) from exc
    if path.suffix == ".layout":
        return parse_overcooked_layout(text, source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise LayoutError([LayoutProblem(source, f"invalid TOML: {exc}")]) from exc
    return parse_layout(data, source)


def parse_overcooked_layout(text: str, source: str = "<layout>") -> Layout:
    """Import an Overcooked-AI `.layout` file: a Python dict literal, never executed."""
    return parse_layout(overcooked_fields(text, source)[0], source)


# The keys of a `.layout` dict that carry over into a Steakhouse layout; the others (rewards,
# soup recipes, shaping) have no counterpart and are reported as ignored by `layout import`.
OVERCOOKED_KEYS = frozenset({"grid", "start_order_list", "cook_time", "chop_time", "wash_time"})


def overcooked_fields(text: str, source: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """A `.layout` dict literal read safely (`ast.literal_eval`): the layout mapping for
    `parse_layout`, and the raw dict as written."""
    try:
        data = ast.literal_eval(text)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError) as exc:
        # TypeError: an unhashable dict key such as {[1]: 2}; the last two: absurdly deep nesting.
        raise LayoutError([LayoutProblem(source, f"not a Python dict literal: {exc}")]) from exc
    if not isinstance(data, dict):
        raise LayoutError([LayoutProblem(source, "a .layout file must hold a dict literal")])
    orders = data.get("start_order_list")
    n_orders = len([o for o in str(orders).split(",") if o.strip()]) if orders else DEFAULTS["orders"]
    grid = data.get("grid")
    if isinstance(grid, str):
        # .layout grids indent continuation rows to line up under the first; rows never start
        # with floor, so the indentation is not part of the map. (TOML grids keep every column.)
        grid = "\n".join(r.strip() for r in grid.split("\n"))
    converted = {
        "name": Path(source).stem,
        "family": "imported",
        "grid": grid,
        "orders": n_orders,
    }
    for key in ("cook_time", "chop_time", "wash_time"):
        if key in data:
            converted[key] = data[key]
    return converted, data


def available_layouts(directory: Path | None = None) -> dict[str, Layout]:
    """Every valid layout by name: the shipped ones, then a lab's own from STEAKHOUSE_LAYOUTS_DIR
    and `directory` (repo.layout_dirs). Invalid files raise (a study must not start), and so
    does a name given twice."""
    try:
        folders = layout_dirs(directory)
    except FileNotFoundError as exc:
        raise LayoutError([LayoutProblem(str(directory or ""), str(exc))]) from None
    found: dict[str, Layout] = {}
    where: dict[str, Path] = {}
    # Overcooked-AI .layout files count too, so a study can name one by its file's stem.
    for folder in folders:
        for path in sorted(p for p in folder.glob("*") if p.suffix in LAYOUT_SUFFIXES):
            layout = load_layout(path)
            if layout.name in found:
                message = f"duplicate layout name {layout.name!r} (also in {where[layout.name]})"
                raise LayoutError([LayoutProblem(str(path), message)])
            found[layout.name], where[layout.name] = layout, path
    return found


def resolve_layout(name_or_path: str, directory: Path | None = None) -> Layout:
    """A layout by name from layouts/, a generated kitchen by its name (`generated_<seed>`,
    domain/kitchen_gen.py), or from a file path."""
    path = Path(name_or_path)
    if path.suffix in (".toml", ".layout") and path.exists():
        return load_layout(path)
    layouts = available_layouts(directory)
    if name_or_path not in layouts:
        seed = name_or_path.removeprefix("generated_")
        if name_or_path.startswith("generated_") and seed.isdigit():
            return generate_layout(int(seed))
        raise KeyError(f"unknown layout {name_or_path!r}; known: {', '.join(sorted(layouts))} (or generated_<seed>)")
    return layouts[name_or_path]


def sim_set(directory: Path | None = None) -> list[Layout]:
    return [lay for lay in available_layouts(directory).values() if lay.sim_set]


def generate_layout(seed: int) -> Layout:
    """Generated kitchen `seed` (domain/kitchen_gen.py draws it), validated like a layout file."""
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    data = {
        "name": generated_name(seed),
        "family": GENERATED_FAMILY,
        "description": f"generated kitchen, seed {seed} (steakhouse.domain.kitchen_gen)",
        "grid": "\n".join(generate_grid(seed)) + "\n",
        **DEFAULTS,
    }
    return parse_layout(data, source=f"<generated {seed}>")


def layout_toml(layout: Layout) -> str:
    """A layout file for `layouts/` (the keys of the shipped ones), starts marked '1' and '2'."""
    rows = [list(row) for row in layout.grid]
    for (x, y), mark in ((layout.human_start, tiles.HUMAN_START), (layout.robot_start, tiles.ROBOT_START)):
        rows[y][x] = mark
    lines = [
        f"# {layout.description}",
        f'name = "{layout.name}"',
        f'family = "{layout.family}"',
        f'description = "{layout.description}"',
        *(f"{key} = {getattr(layout, key)}" for key in DEFAULTS),
        'grid = """',
        *("".join(row) for row in rows),
        '"""',
    ]
    return "\n".join(lines) + "\n"
