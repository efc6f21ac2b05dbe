"""lazy_rng draws exactly what make_rng draws, and builds nothing when nothing is drawn."""

from __future__ import annotations

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.domain import subtasks
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.rules import step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import HUMAN, ROBOT, initial_state
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.lazy_rng import lazy_rng


@pytest.mark.parametrize(("seed", "stream", "tick"), [(0, "human", 0), (7, "robot", 31), (123456, "human", 399)])
def test_same_draws_as_make_rng(seed: int, stream: str, tick: int) -> None:
    eager, lazy = make_rng(seed, stream, tick), lazy_rng(seed, stream, tick)
    for _ in range(20):
        assert lazy.random() == eager.random()
        assert int(lazy.integers(5)) == int(eager.integers(5))


def test_built_only_at_the_first_draw() -> None:
    rng = lazy_rng(3, "human", 4)
    assert object.__getattribute__(rng, "_rng") is None
    rng.random()
    assert object.__getattribute__(rng, "_rng") is not None


def test_negative_seed_refused_like_make_rng() -> None:
    with pytest.raises(ValueError):
        lazy_rng(-1, "human", 0)


def test_next_action_unchanged_along_an_episode() -> None:
    """Every subtask's next action, for both agents, along a walk: the lazy generator gives the
    action the eager one gives (it is what trials store and replay checks)."""
    k = kitchen(resolve_layout("island_1"), FovConfig(), 1)
    state = initial_state(k.layout)
    for tick in range(40):
        for who, stream in ((HUMAN, "human"), (ROBOT, "robot")):
            for name in subtasks.available(state.agents[who].holding):
                eager = subtasks.next_action(k.layout, k.paths, state, who, name, make_rng(5, stream, tick))
                lazy = subtasks.next_action(k.layout, k.paths, state, who, name, lazy_rng(5, stream, tick))
                assert lazy == eager
        human, robot = (
            subtasks.next_action(
                k.layout, k.paths, state, who, subtasks.available(state.agents[who].holding)[0], make_rng(5, s, tick)
            )
            for who, s in ((HUMAN, "human"), (ROBOT, "robot"))
        )
        state, _ = step(k.layout, state, (human, robot))
