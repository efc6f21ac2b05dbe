"""Generated kitchens: valid, reproducible from their seed, closed, one connected floor that
reaches every station; usable by name anywhere a layout name is asked for."""

from __future__ import annotations

import subprocess
import sys
from collections import deque
from pathlib import Path

import pytest
from steakhouse.domain import tiles
from steakhouse.domain.kitchen_gen import FAMILY, generate_grid
from steakhouse.domain.layout import NEIGHBOURS, generate_layout, load_layout, resolve_layout
from steakhouse.sim.experiment import layout_set

SEEDS = range(60)


def floor_component(layout, start):  # type: ignore[no-untyped-def]
    seen, queue = {start}, deque([start])
    while queue:
        x, y = queue.popleft()
        for dx, dy in NEIGHBOURS:
            p = (x + dx, y + dy)
            if p not in seen and layout.walkable(p):
                seen.add(p)
                queue.append(p)
    return seen


@pytest.mark.parametrize("seed", SEEDS)
def test_every_generated_kitchen_is_valid_and_fully_reachable(seed: int) -> None:
    layout = generate_layout(seed)
    assert layout.name == f"generated_{seed}" and layout.family == FAMILY
    assert generate_grid(seed) == generate_grid(seed)
    floor = {(x, y) for y in range(layout.height) for x in range(layout.width) if layout.walkable((x, y))}
    reach = floor_component(layout, layout.human_start)
    assert reach == floor and layout.robot_start in reach  # one connected floor
    assert layout.human_start != layout.robot_start
    for ch in (tiles.ONION_DISPENSER, tiles.MEAT_DISPENSER, tiles.PLATE_DISPENSER, tiles.SINK, tiles.BOARD):
        for x, y in layout.positions(ch):
            assert any((x + dx, y + dy) in reach for dx, dy in NEIGHBOURS), (seed, ch)
    for ch in (tiles.GRILL, tiles.SERVING):
        assert layout.positions(ch)


def test_seeds_make_different_kitchens_and_names_resolve() -> None:
    grids = {tuple(generate_grid(seed)) for seed in SEEDS}
    assert len(grids) == len(SEEDS)
    assert resolve_layout("generated_7") == generate_layout(7)
    assert [lay.name for lay in layout_set("generated:3")] == ["generated_0", "generated_1", "generated_2"]
    with pytest.raises(ValueError, match="positive number"):
        layout_set("generated:0")
    with pytest.raises(KeyError, match="generated_<seed>"):
        resolve_layout("generated_x")


def test_the_cli_writes_layout_files_that_check_and_load(tmp_path: Path) -> None:
    def cli(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "steakhouse.cli.main", "layout", *args], capture_output=True, text=True, timeout=60
        )

    made = cli("generate", "--seed", "4", "--count", "3", "--out", str(tmp_path))
    assert made.returncode == 0, made.stderr
    files = sorted(tmp_path.glob("*.toml"))
    assert [f.name for f in files] == ["generated_4.toml", "generated_5.toml", "generated_6.toml"]
    checked = cli("check", str(tmp_path))
    assert checked.returncode == 0, checked.stderr
    assert load_layout(files[0]).grid == generate_layout(4).grid
    printed = cli("generate", "--seed", "4")
    assert printed.returncode == 0 and 'name = "generated_4"' in printed.stdout
    assert cli("generate", "--count", "2").returncode == 2
