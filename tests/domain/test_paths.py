"""Shortest-path tables against a brute-force forward BFS over (position, facing)."""

from __future__ import annotations

from collections import deque
from functools import cache

import hypothesis.strategies as st
from hypothesis import given, settings
from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos, available_layouts
from steakhouse.domain.paths import UNREACHABLE, PathTables, build_path_tables
from steakhouse.domain.state import DIRECTIONS, FACINGS, Action, AgentState


def brute_force(layout: Layout, start: AgentState, target: Pos) -> int:
    """Fewest move actions until standing next to `target` and facing it (the other agent ignored)."""

    def ready(pos: Pos, facing: Pos) -> bool:
        return (pos[0] + facing[0], pos[1] + facing[1]) == target

    frontier = deque([(start.pos, start.facing, 0)])
    seen = {(start.pos, start.facing)}
    while frontier:
        pos, facing, d = frontier.popleft()
        if ready(pos, facing):
            return d
        for move in DIRECTIONS.values():
            nxt = (pos[0] + move[0], pos[1] + move[1])
            key = (nxt if layout.walkable(nxt) else pos, move)
            if key not in seen:
                seen.add(key)
                frontier.append((*key, d + 1))
    return int(UNREACHABLE)


@cache
def repo_tables() -> dict[str, PathTables]:
    return {name: build_path_tables(lay) for name, lay in available_layouts().items()}


REPO_NAMES = sorted(available_layouts())


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(REPO_NAMES), data=st.data())
def test_repository_tables_match_bfs(name: str, data: st.DataObject) -> None:
    paths = repo_tables()[name]
    layout = paths.layout
    agent = AgentState(data.draw(st.sampled_from(layout.floor)), data.draw(st.sampled_from(FACINGS)))
    target = data.draw(st.sampled_from(paths.targets))
    assert paths.distance(agent, target) == brute_force(layout, agent, target)


# Random small rooms: a closed border, the inside a mix of floor and counters (not validated
# layouts: the tables only need the grid, and odd rooms find odd corners).
@st.composite
def rooms(draw: st.DrawFn) -> Layout:
    w, h = draw(st.integers(3, 7)), draw(st.integers(3, 6))
    inner = [
        "".join(draw(st.sampled_from([tiles.FLOOR, tiles.FLOOR, tiles.COUNTER, tiles.GRILL])) for _ in range(w - 2))
        for _ in range(h - 2)
    ]
    rows = ["X" * w, *(f"X{r}X" for r in inner), "X" * w]
    return Layout(name="room", family="test", grid=tuple(rows), human_start=(1, 1), robot_start=(1, 1))


@settings(max_examples=40, deadline=None)
@given(room=rooms())
def test_random_room_tables_match_bfs_everywhere(room: Layout) -> None:
    paths = build_path_tables(room)
    floor = [(x, y) for y in range(room.height) for x in range(room.width) if room.walkable((x, y))]
    for target in paths.targets:
        assert room.tile(target) != tiles.FLOOR
        for pos in floor:
            for facing in FACINGS:
                agent = AgentState(pos, facing)
                assert paths.distance(agent, target) == brute_force(room, agent, target), (room.grid, agent, target)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(REPO_NAMES), data=st.data())
def test_best_actions_make_one_step_of_progress(name: str, data: st.DataObject) -> None:
    paths = repo_tables()[name]
    layout = paths.layout
    agent = AgentState(data.draw(st.sampled_from(layout.floor)), data.draw(st.sampled_from(FACINGS)))
    target = data.draw(st.sampled_from(paths.targets))
    here = paths.distance(agent, target)
    best = paths.best_actions(agent, target)
    if here == 0:
        assert best == [Action.INTERACT]
        return
    assert best and all(a in DIRECTIONS for a in best)
    for action in best:
        d = DIRECTIONS[action]
        nxt = (agent.pos[0] + d[0], agent.pos[1] + d[1])
        after = AgentState(nxt if layout.walkable(nxt) else agent.pos, d)
        assert paths.distance(after, target) == here - 1
    assert paths.distance_from(agent.pos, target) <= here


def test_every_station_is_a_target_and_targets_are_indexed() -> None:
    for paths in repo_tables().values():
        stations = [p for ch in tiles.STATIONS for p in paths.layout.positions(ch)]
        assert set(stations) <= set(paths.targets)
        assert all(paths.index[t] == i for i, t in enumerate(paths.targets))
