"""Layout loading and validation: every problem named with file, row and column."""

from __future__ import annotations

from pathlib import Path

import pytest
from steakhouse.domain import tiles
from steakhouse.domain.layout import (
    Layout,
    LayoutError,
    LayoutProblem,
    available_layouts,
    load_layout,
    parse_layout,
    parse_overcooked_layout,
    resolve_layout,
    sim_set,
)

DATA = Path(__file__).parent / "data"
REPO = Path(__file__).resolve().parents[2]

# The smallest valid kitchen: one of every station along the top wall.
VALID = """
XMOPBWDSX
X1     2X
XXXXXXXXX
"""


def problems_of(grid: str, **extra: object) -> list[LayoutProblem]:
    with pytest.raises(LayoutError) as err:
        parse_layout({"grid": grid, **extra}, "k.toml")
    assert str(err.value) == "\n".join(str(p) for p in err.value.problems)
    return err.value.problems


def where(problems: list[LayoutProblem]) -> list[tuple[int | None, int | None]]:
    return [(p.row, p.col) for p in problems]


def test_valid_layout_facts() -> None:
    lay = parse_layout({"grid": VALID, "name": "tiny", "cook_time": 3}, "tiny.toml")
    assert (lay.width, lay.height) == (9, 3)
    assert lay.human_start == (1, 1) and lay.robot_start == (7, 1)
    # Starts are floor in the stored grid, so walking and visibility treat them as floor.
    assert lay.tile((1, 1)) == tiles.FLOOR and lay.walkable((7, 1))
    assert lay.positions(tiles.GRILL) == ((3, 0),)
    assert lay.cook_time == 3 and lay.chop_time == 2 and lay.orders == 4 and lay.horizon == 400
    assert lay.tile((-1, 0)) == tiles.COUNTER and not lay.walkable((99, 99))  # outside = wall


def test_to_dict_round_trips() -> None:
    lay = parse_layout({"grid": VALID, "name": "tiny", "family": "island", "sim_set": True})
    data = lay.to_dict()
    assert data["grid"][1] == "X1     2X"  # the public grid shows the starts again
    fields = {k: v for k, v in data.items() if k not in ("width", "height")}
    again = parse_layout({**fields, "grid": "\n".join(data["grid"])})
    assert again == lay


def test_ragged_row_names_the_row() -> None:
    found = problems_of("\nXMOPBWDSX\nX1     2X\nXXXXXXXX\n")
    assert [p.message for p in found] == ["ragged row: 8 characters, the first row has 9"]
    assert where(found) == [(3, None)]


def test_unknown_character_names_row_and_column() -> None:
    found = problems_of("\nXMOPBWDSX\nX1  Q  2X\nXXXXXXXXX\n")
    assert where(found) == [(2, 5)]
    assert "unknown character 'Q'" in found[0].message
    assert str(found[0]) == "k.toml:row 2:col 5: unknown character 'Q'"


@pytest.mark.parametrize(("char", "who"), [("1", "human"), ("2", "robot")])
def test_missing_start(char: str, who: str) -> None:
    found = problems_of(VALID.replace(char, " "))
    assert [p.message for p in found] == [f"missing {who} start '{char}'"]


def test_duplicate_start_points_at_the_second() -> None:
    found = problems_of(VALID.replace("X1     2X", "X1  1  2X"))
    assert [p.message for p in found] == ["duplicate human start '1'"]
    assert where(found) == [(2, 5)]


@pytest.mark.parametrize("char", sorted(tiles.STATIONS))
def test_missing_station(char: str) -> None:
    found = problems_of(VALID.replace(char, "X"))
    assert [p.message for p in found] == [f"missing station: {tiles.STATION_NAMES[char]} ('{char}')"]


def test_unreachable_station_names_its_tile() -> None:
    walled = "\nXMOBWDSXX\nX1    2XP\nXXXXXXXXX\n"
    found = problems_of(walled)
    assert [p.message for p in found] == ["grill ('P') cannot be reached by any agent"]
    assert where(found) == [(2, 9)]


def test_station_reachable_by_one_agent_is_enough() -> None:
    # The robot's room holds the sink; the human cannot get there, the robot can.
    grid = "\nXMOPBDSXXX\nX1     X2W\nXXXXXXXXXX\n"
    lay = parse_layout({"grid": grid})
    assert lay.positions(tiles.SINK) == ((9, 1),)


def test_dispenser_cut_off_from_both_starts() -> None:
    grid = "\nXMOPBWSXX\nX1    2XX\nXXXXXXX D\nXXXXXXXXX\n"
    found = problems_of(grid)
    assert any("plate dispenser ('D') cannot be reached" in p.message and (p.row, p.col) == (3, 9) for p in found)


@pytest.mark.parametrize(
    ("grid", "at"),
    [("\nXMOPBWDSX\nX1     2X\nXXX XXXXX\n", (3, 4)), ("\nXMOPBWDSX\n 1     2X\nXXXXXXXXX\n", (2, 1))],
)
def test_floor_on_the_border_is_refused(grid: str, at: tuple[int, int]) -> None:
    found = problems_of(grid)
    assert where(found) == [at]
    assert "floor on the border" in found[0].message


def test_all_problems_reported_in_one_pass() -> None:
    found = problems_of("\nXMOPBWDSX\nX1  Q   X\nXXXXXXXXXX\n", cook_time=0, colour="red")
    messages = [p.message for p in found]
    assert any(m.startswith("unknown key 'colour'") for m in messages)
    assert "'cook_time' must be a positive integer, got 0" in messages
    assert any(m.startswith("unknown character 'Q'") for m in messages)
    assert any(m.startswith("ragged row") for m in messages)
    assert "missing robot start '2'" in messages


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ({"orders": True}, "'orders' must be a positive integer, got True"),
        ({"horizon": "400"}, "'horizon' must be a positive integer, got '400'"),
        ({"wash_time": -2}, "'wash_time' must be a positive integer, got -2"),
        ({"sim_set": "false"}, "'sim_set' must be true or false, got 'false'"),
        ({"family": 3}, "'family' must be a string, got 3"),
        ({"name": 7}, "'name' must be a string"),
    ],
)
def test_bad_parameters(extra: dict[str, object], message: str) -> None:
    assert [p.message for p in problems_of(VALID, **extra)] == [message]


@pytest.mark.parametrize("grid", [None, "", "\n\n", 42])
def test_missing_or_empty_grid(grid: object) -> None:
    with pytest.raises(LayoutError, match="'grid' must be a non-empty multi-line string"):
        parse_layout({"grid": grid} if grid is not None else {})


def test_invalid_toml_and_unreadable_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('grid = """\nXX\n')
    with pytest.raises(LayoutError, match=r"bad\.toml: invalid TOML"):
        load_layout(bad)
    with pytest.raises(LayoutError, match="cannot read file"):
        load_layout(tmp_path / "absent.toml")


def test_toml_file_problems_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text('name = "broken"\ngrid = """\nXMOPBWDSX\nX1  Q  2X\nXXXXXXXXX\n"""\n')
    with pytest.raises(LayoutError) as err:
        load_layout(path)
    assert [str(p) for p in err.value.problems] == [f"{path}:row 2:col 5: unknown character 'Q'"]


def test_repository_layouts_and_sim_set() -> None:
    layouts = available_layouts()
    assert {"practice", "island_1", "island_2", "peninsula_2", "peninsula_3", "u_shaped_2", "u_shaped_3"} <= set(
        layouts
    )
    families = sorted(lay.family for lay in sim_set())
    assert families == ["island", "island", "peninsula", "peninsula", "u_shaped", "u_shaped"]
    assert all(isinstance(lay, Layout) and lay.sim_set for lay in sim_set())


def test_resolve_by_name_path_and_unknown(tmp_path: Path) -> None:
    by_name = resolve_layout("practice")
    assert by_name.name == "practice"
    assert resolve_layout(str(REPO / "layouts" / "practice.toml")) == by_name
    own = tmp_path / "mine.toml"
    own.write_text(f'name = "mine"\ngrid = """{VALID}"""\n')
    assert resolve_layout(str(own)).name == "mine"
    with pytest.raises(KeyError, match=r"unknown layout 'nowhere'; known: .*practice"):
        resolve_layout("nowhere")


def test_duplicate_layout_names_in_a_folder(tmp_path: Path) -> None:
    for stem in ("a", "b"):
        (tmp_path / f"{stem}.toml").write_text(f'name = "same"\ngrid = """{VALID}"""\n')
    with pytest.raises(LayoutError, match="duplicate layout name 'same'"):
        available_layouts(tmp_path)


# --- Overcooked-AI .layout import ----------------------------------------------------------------


def test_overcooked_layout_imports_the_original_10x15_steak() -> None:
    lay = load_layout(DATA / "10x15_steak.layout")
    assert lay.name == "10x15_steak" and lay.family == "imported"
    assert (lay.width, lay.height) == (15, 10)
    assert lay.orders == 2  # 'steak, steak'
    assert (lay.cook_time, lay.chop_time, lay.wash_time) == (15, 5, 5)
    assert lay.human_start == (8, 4) and lay.robot_start == (10, 6)
    assert lay.grid[1] == "O      X      X"  # continuation rows lose their indentation only
    assert lay.grid[9] == "XXXXXXXXWDPOSXX"


@pytest.mark.parametrize(
    "payload",
    [
        "__import__('os').system('touch {marker}')",
        '{{"grid": __import__("os").system("touch {marker}")}}',
        '{{"grid": "XX", "cook_time": open("{marker}", "w").write("x")}}',
    ],
)
def test_overcooked_layout_with_code_is_refused_without_running(tmp_path: Path, payload: str) -> None:
    marker = tmp_path / "pwned"
    path = tmp_path / "evil.layout"
    path.write_text(payload.format(marker=marker))
    with pytest.raises(LayoutError, match="not a Python dict literal"):
        load_layout(path)
    assert not marker.exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1, 2, 3]", "a .layout file must hold a dict literal"),
        ("{[1]: 2}", "not a Python dict literal"),
        ("{'grid': ", "not a Python dict literal"),
    ],
)
def test_overcooked_layout_malformed(text: str, message: str) -> None:
    with pytest.raises(LayoutError, match=message):
        parse_overcooked_layout(text, "x.layout")


def test_overcooked_layout_is_validated_like_toml() -> None:
    text = '{"grid": """XXXX\n               X12X\n               XXXX""", "start_order_list": "steak"}'
    with pytest.raises(LayoutError) as err:
        parse_overcooked_layout(text, "small.layout")
    assert "missing station: grill ('P')" in [p.message for p in err.value.problems]
