"""World state serialisation, actions and the seeding helper."""

from __future__ import annotations

import json

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import given, settings
from steakhouse.domain.layout import available_layouts
from steakhouse.domain.rules import step
from steakhouse.domain.seeding import STREAMS, make_rng
from steakhouse.domain.state import ACTIONS, Action, WorldState, initial_state, state_digest, state_json

LAYOUTS = available_layouts()


def test_action_labels_parse_back() -> None:
    assert [a.label for a in ACTIONS] == ["up", "down", "left", "right", "stay", "interact"]
    assert all(Action.parse(a.label) is a for a in ACTIONS)
    assert Action.parse("INTERACT") is Action.INTERACT
    with pytest.raises(ValueError, match="unknown action 'jump'; one of up, down"):
        Action.parse("jump")


def test_initial_state_is_empty_and_knows_its_orders() -> None:
    lay = LAYOUTS["practice"]
    s = initial_state(lay)
    assert s.tick == 0 and s.human.pos == lay.human_start and s.robot.pos == lay.robot_start
    assert s.human.holding is None and s.counters == () and s.orders == lay.orders == s.orders_left
    assert s.grills == (None,) * len(lay.positions("P")) and not s.done


@settings(max_examples=30, deadline=None)
@given(name=st.sampled_from(sorted(LAYOUTS)), seed=st.integers(0, 2**16), n=st.integers(1, 120))
def test_states_round_trip_json_and_hash_stably(name: str, seed: int, n: int) -> None:
    lay = LAYOUTS[name]
    rng = np.random.default_rng(seed)
    s = initial_state(lay)
    for _ in range(n):
        s, _ = step(lay, s, (Action(int(rng.integers(6))), Action(int(rng.integers(6)))))
    again = WorldState.from_dict(json.loads(json.dumps(s.to_dict())))
    assert again == s and hash(again) == hash(s)
    assert isinstance(again.agents[0].pos, tuple) and all(isinstance(p, tuple) for p, _ in again.counters)
    assert state_json(s) == json.dumps(s.to_dict(), sort_keys=True)


def test_the_digest_text_is_json_dumps_sorted_on_every_state_of_whole_episodes() -> None:
    # Every station state, held item and counter object the greedy pair goes through (orders
    # finished on every sim layout), plus the generic encoder's view of the same states.
    import hashlib

    from steakhouse.agents.context import kitchen
    from steakhouse.agents.registry import make_policy
    from steakhouse.domain.layout import sim_set
    from steakhouse.sim.episode import run_episode

    seen = 0
    for layout in sim_set():
        k = kitchen(layout)
        result = run_episode(k, make_policy("greedy", k, {}), 0, record=True)
        for row in result.trajectory or []:
            s = WorldState.from_dict(row["state"])
            reference = json.dumps(s.to_dict(), sort_keys=True)
            assert state_json(s) == reference
            assert state_digest(s) == hashlib.sha256(reference.encode()).hexdigest() == row["digest"]
            seen += bool(s.counters) and any(v is not None for v in s.grills + s.boards + s.sinks)
    assert seen > 0


def test_make_rng_is_a_pure_function_of_seed_stream_and_tick() -> None:
    def draws(seed: int, stream: str, tick: int) -> list[float]:
        return make_rng(seed, stream, tick).random(4).tolist()

    assert draws(7, "human", 12) == draws(7, "human", 12)
    others = [
        draws(8, "human", 12),
        draws(7, "robot", 12),
        draws(7, "human", 13),
        draws(7, "episode", 12),
        draws(7, "participant", 12),
        draws(7, "kitchen", 12),
    ]
    assert all(o != draws(7, "human", 12) for o in others)
    assert set(STREAMS) == {"human", "robot", "episode", "participant", "kitchen"}
    with pytest.raises(ValueError, match="seed must be non-negative"):
        make_rng(-1)
    with pytest.raises(KeyError):
        make_rng(1, "weather")
