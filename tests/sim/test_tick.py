"""The tick core: pure, one serialisation that round-trips (JSON and CSV cells), and episodes
through it are deterministic and replay with the one replayer."""

from __future__ import annotations

import json
from dataclasses import FrozenInstanceError

import numpy as np
import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import ACTIONS, Action, chain_digest, initial_state, state_digest
from steakhouse.sim.episode import run_episode
from steakhouse.sim.replay import replay
from steakhouse.sim.tick import Tick, advance

K = kitchen(resolve_layout("island_1"))


def _walk(steps: int, seed: int) -> list[Tick]:
    rng = np.random.default_rng(seed)
    state, kb = initial_state(K.layout), K.knowledge.initial(initial_state(K.layout))
    ticks = []
    for _ in range(steps):
        h, r = rng.integers(len(ACTIONS), size=2)
        tick = advance(K, state, kb, (ACTIONS[int(h)], ACTIONS[int(r)]), human_subtask="pickup_meat")
        ticks.append(tick)
        state, kb = tick.state, tick.kb
    return ticks


def test_advance_is_pure_and_measures_the_state_after_the_step() -> None:
    state = initial_state(K.layout)
    kb = K.knowledge.initial(state)
    a = advance(K, state, kb, (Action.RIGHT, Action.INTERACT), human_subtask="pickup_onion", interrupt=True)
    b = advance(K, state, kb, (Action.RIGHT, Action.INTERACT), human_subtask="pickup_onion", interrupt=True)
    assert a == b and a.tick == 0 and a.state.tick == 1
    assert a.digest == state_digest(a.state) and a.kb_gap == K.knowledge.gap(a.kb, a.state)
    assert a.robot_in_view == K.knowledge.fov.visible(a.state.human.pos, a.state.human.facing, a.state.robot.pos)
    assert set(a.fov) == K.knowledge.fov.tiles(a.state.human.pos, a.state.human.facing)
    assert list(a.fov) == sorted(a.fov, key=lambda p: (p[1], p[0]))
    assert a.human_outcome == "active" and a.interrupt
    with pytest.raises(FrozenInstanceError):
        a.tick = 3  # type: ignore[misc]


def test_a_perfect_human_knows_the_world() -> None:
    for tick in _walk(40, 1):
        assert advance(K, tick.state, tick.kb, (Action.STAY, Action.STAY), perfect_kb=True).kb_gap == 0


def test_rows_round_trip_through_json_and_csv_cells() -> None:
    ticks = _walk(80, 2)
    assert any(t.kb.seen != (None,) * len(t.kb.seen) for t in ticks)  # the watch state is exercised
    for tick in ticks:
        row = json.loads(json.dumps(tick.to_row()))
        assert Tick.from_row(row, K.knowledge.keys) == tick
        cells = {
            k: v if isinstance(v, str) else json.dumps(v) if isinstance(v, dict | list) else str(v)
            for k, v in row.items()
            if v is not None
        }
        assert Tick.from_row(cells, K.knowledge.keys) == tick


def test_a_malformed_row_is_refused() -> None:
    row = _walk(1, 3)[0].to_row()
    with pytest.raises(ValueError, match="not a boolean"):
        Tick.from_row({**row, "interrupt": "perhaps"})
    with pytest.raises(KeyError):
        Tick.from_row({k: v for k, v in row.items() if k != "state"})


@pytest.mark.parametrize("perfect", [False, True])
def test_episodes_through_the_core_are_deterministic_and_replay(perfect: bool) -> None:
    k = kitchen(resolve_layout("peninsula_1"))
    policy = make_policy("greedy", k, {})
    a = run_episode(k, policy, 9, record=True, perfect_human=perfect)
    b = run_episode(k, policy, 9, record=True, perfect_human=perfect)
    assert a.trajectory is not None and a.trajectory == b.trajectory and a.summary() == b.summary()
    result = replay(k, 9, a.trajectory, perfect_kb=perfect, check_human=False)  # see check_replay
    assert result.ok and len(result.ticks) == a.timesteps
    assert result.digest == a.digest == chain_digest(r["digest"] for r in a.trajectory)
    assert [t.to_row() | {"robot_info": r["robot_info"]} for t, r in zip(result.ticks, a.trajectory, strict=True)] == (
        a.trajectory
    )
