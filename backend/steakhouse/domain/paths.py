"""Shortest paths, precomputed once per layout and shared by the human, the planners and the server.

Facing matters for interaction, so the search runs over (position, facing). For every tile an
agent can interact with, `dist[t, y, x, f]` is the fewest actions from (x, y) facing f until the
agent stands next to tile t facing it (ready to interact); moves into non-floor tiles turn in place.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from steakhouse.domain import tiles
from steakhouse.domain.layout import NEIGHBOURS, Layout, Pos
from steakhouse.domain.state import ACTIONS, DIRECTIONS, FACING_INDEX, FACINGS, Action, AgentState

UNREACHABLE = np.iinfo(np.int16).max
BEST_LIMIT = 100_000
MOVES: tuple[Action, ...] = (Action.UP, Action.DOWN, Action.LEFT, Action.RIGHT)


@dataclass(frozen=True)
class PathTables:
    layout: Layout
    targets: tuple[Pos, ...]
    dist: np.ndarray  # int16 [n_targets, height, width, 4]
    index: dict[Pos, int] = field(repr=False)
    # The same distances as nested Python lists [t][y][x][f] (indexing them is several times
    # cheaper than a numpy scalar read, and the planners' rollouts ask millions of times), and
    # best_actions' answers, a pure function of their arguments.
    rows: list = field(init=False, repr=False, compare=False)
    _best: dict[tuple, tuple[Action, ...]] = field(init=False, repr=False, compare=False, default_factory=dict)
    # subtasks.next_action's deterministic part, per (state, agent, subtask).
    memo: dict[tuple, tuple] = field(init=False, repr=False, compare=False, default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rows", self.dist.tolist())

    def __reduce__(self) -> tuple[type[PathTables], tuple[Layout, tuple[Pos, ...], np.ndarray, dict[Pos, int]]]:
        # Pickled (and deep-copied) by its constructor: compiled by mypyc (steakhouse/_native.py)
        # a frozen class cannot be restored attribute by attribute; the derived rows are rebuilt
        # and the memos start empty (they hold pure functions of their keys).
        return (PathTables, (self.layout, self.targets, self.dist, self.index))

    def distance(self, agent: AgentState, target: Pos) -> int:
        x, y = agent.pos
        return self.rows[self.index[target]][y][x][FACING_INDEX[agent.facing]]

    def distance_at(self, pos: Pos, facing: Pos, target: Pos) -> int:
        """`distance` for an agent at pos facing `facing` (no AgentState needed)."""
        return self.rows[self.index[target]][pos[1]][pos[0]][FACING_INDEX[facing]]

    def distance_from(self, pos: Pos, target: Pos) -> int:
        """Fewest actions from pos with the best facing (used for costs between abstract states)."""
        x, y = pos
        return int(self.dist[self.index[target], y, x].min())

    def nearest(self, agent: AgentState, candidates: tuple[Pos, ...]) -> Pos | None:
        x, y = agent.pos
        f = FACING_INDEX[agent.facing]
        rows, index = self.rows, self.index
        best: Pos | None = None
        best_d = UNREACHABLE
        for c in candidates:
            d = rows[index[c]][y][x][f]
            if d < best_d:
                best, best_d = c, d
        return best

    def best_actions(self, agent: AgentState, target: Pos, blocked: Pos | None = None) -> list[Action]:
        """Actions that make the most progress toward interacting with `target`.

        `blocked` is a tile treated as occupied (the other agent): a move into it only turns.
        Returns [INTERACT] when already in place; otherwise the moves with the smallest remaining
        distance (ties are for the caller's seeded RNG to break).
        """
        key = (agent.pos, agent.facing, target, blocked)
        found = self._best.get(key)
        if found is None:
            if len(self._best) >= BEST_LIMIT:
                self._best.clear()  # bounded: a long-running server must not grow without end
            found = self._best[key] = self._best_actions(agent, target, blocked)
        return list(found)

    def _best_actions(self, agent: AgentState, target: Pos, blocked: Pos | None) -> tuple[Action, ...]:
        table = self.rows[self.index[target]]
        here = self.distance(agent, target)
        if here == 0:
            return (Action.INTERACT,)
        scored: list[tuple[int, Action]] = []
        for action in MOVES:
            d = DIRECTIONS[action]
            nxt = (agent.pos[0] + d[0], agent.pos[1] + d[1])
            pos = nxt if self.layout.walkable(nxt) and nxt != blocked else agent.pos
            scored.append((table[pos[1]][pos[0]][FACING_INDEX[d]], action))
        best = min(s for s, _ in scored)
        return tuple(a for s, a in scored if s == best)


def _goal_states(layout: Layout, target: Pos) -> list[tuple[Pos, int]]:
    goals = []
    for dx, dy in NEIGHBOURS:
        p = (target[0] - dx, target[1] - dy)
        if layout.walkable(p):
            goals.append((p, FACING_INDEX[(dx, dy)]))
    return goals


def build_path_tables(layout: Layout) -> PathTables:
    h, w = layout.height, layout.width
    targets = tuple(
        (x, y)
        for y in range(h)
        for x in range(w)
        if layout.grid[y][x] != tiles.FLOOR and any(layout.walkable((x + dx, y + dy)) for dx, dy in NEIGHBOURS)
    )
    dist = np.full((len(targets), h, w, 4), UNREACHABLE, dtype=np.int16)
    for t, target in enumerate(targets):
        table = dist[t]
        queue: deque[tuple[Pos, int]] = deque()
        for pos, f in _goal_states(layout, target):
            table[pos[1], pos[0], f] = 0
            queue.append((pos, f))
        # Reverse BFS: which (pos, facing) reach (p, f) in one move action?
        while queue:
            (px, py), f = queue.popleft()
            d = table[py, px, f] + 1
            dx, dy = FACINGS[f]
            preds: list[Pos] = []
            back = (px - dx, py - dy)
            if layout.walkable(back):
                preds.append(back)  # stepped forward from behind
            if not layout.walkable((px + dx, py + dy)):
                preds.append((px, py))  # turned in place toward a non-floor tile
            for qx, qy in preds:
                for g in range(4):
                    if table[qy, qx, g] > d:
                        table[qy, qx, g] = d
                        queue.append(((qx, qy), g))
    return PathTables(layout, targets, dist, {p: i for i, p in enumerate(targets)})


__all__ = ["ACTIONS", "UNREACHABLE", "PathTables", "build_path_tables"]
