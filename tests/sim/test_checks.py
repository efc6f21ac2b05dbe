"""The shipped environment checkers: they pass on every layout, and they catch what they claim to."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import given, settings
from steakhouse import _native
from steakhouse.agents.base import Budget, Decision
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import available_layouts
from steakhouse.domain.rules import Event
from steakhouse.domain.state import Action, WorldState, initial_state
from steakhouse.sim.checks import (
    CheckError,
    check_episode_determinism,
    check_policy_determinism,
    check_replay,
    check_state,
    check_step_determinism,
    random_walk,
)
from steakhouse.sim.episode import run_episode

LAYOUTS = available_layouts()


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(sorted(LAYOUTS)), seed=st.integers(0, 2**32 - 1))
def test_random_walks_are_deterministic_on_every_layout(name: str, seed: int) -> None:
    states = random_walk(LAYOUTS[name], np.random.default_rng(seed), 150)
    assert len(states) == 151 and states[-1].tick == 150


def test_random_walk_is_reproducible_from_its_generator() -> None:
    lay = LAYOUTS["island_1"]
    a = random_walk(lay, np.random.default_rng(4), 80)
    b = random_walk(lay, np.random.default_rng(4), 80)
    assert a == b and a != random_walk(lay, np.random.default_rng(5), 80)


def test_greedy_decisions_are_pure_along_an_episode() -> None:
    k = kitchen(LAYOUTS["peninsula_2"])
    policy = make_policy("greedy", k, {})
    result = run_episode(k, policy, 3, record=True)
    assert result.trajectory is not None
    memory = policy.initial_memory(initial_state(k.layout))
    for row in result.trajectory[:60]:
        state = WorldState.from_dict(row["state"])
        decision = check_policy_determinism(policy, state, memory, (), seed=3)
        memory = decision.memory


def test_episode_determinism_check_passes() -> None:
    k = kitchen(LAYOUTS["practice"])
    result = check_episode_determinism(k, make_policy("greedy", k, {}), 11)
    assert result.completed


# --- the checkers catch broken promises ----------------------------------------------------------


def ill_typed(make: Callable[[], WorldState]) -> WorldState | None:
    """A state built with ill-typed fields, or None where WorldState refuses them: the
    mypyc-compiled state classes check their field types (steakhouse/_native.py), so there an
    ill-typed state cannot exist at all."""
    try:
        return make()
    except TypeError:
        assert _native.mode() == "compiled"
        return None


def test_check_state_catches_unhashable_and_lossy_states() -> None:
    s = initial_state(LAYOUTS["practice"])
    check_state(s)
    unhashable = ill_typed(lambda: replace(s, counters=[((1, 1), "onion")]))  # type: ignore[arg-type]
    if unhashable is not None:
        with pytest.raises(CheckError, match="not hashable"):
            check_state(unhashable)
    # holding as a tuple comes back from JSON a list
    lossy = ill_typed(lambda: s.with_agent(0, replace(s.human, holding=("meat",))))  # type: ignore[arg-type]
    if lossy is not None:
        with pytest.raises(CheckError, match="JSON round trip changed the state"):
            check_state(lossy)


def test_check_step_catches_a_result_that_is_not_a_valid_state() -> None:
    lay = LAYOUTS["practice"]
    s = ill_typed(lambda: replace(initial_state(lay), counters=[]))  # type: ignore[arg-type]
    if s is not None:
        with pytest.raises(CheckError, match="not hashable"):
            check_step_determinism(lay, s, (Action.STAY, Action.STAY))


class Forgetful:
    """A policy that breaks purity on purpose: it keeps a hidden counter."""

    name = "forgetful"

    def __init__(self) -> None:
        self.calls = 0

    def initial_memory(self, state: WorldState) -> Any:
        return None

    def decide(
        self,
        state: WorldState,
        memory: Any,
        events: tuple[Event, ...],
        rng: np.random.Generator,
        budget: Budget | None = None,
    ) -> Decision:
        self.calls += 1
        return Decision(Action.UP if self.calls % 2 else Action.DOWN, self.calls)


class Opaque:
    """Equal to any other Opaque, but refuses to be pickled (cannot go to a worker process)."""

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Opaque)

    def __hash__(self) -> int:
        return 0

    def __reduce__(self) -> str | tuple[Any, ...]:
        raise TypeError("Opaque cannot be pickled")


class Secretive(Forgetful):
    name = "secretive"

    def decide(
        self,
        state: WorldState,
        memory: Any,
        events: tuple[Event, ...],
        rng: np.random.Generator,
        budget: Budget | None = None,
    ) -> Decision:
        return Decision(Action.STAY, Opaque())


def test_check_policy_catches_hidden_state_and_unpicklable_memory() -> None:
    s = initial_state(LAYOUTS["practice"])
    with pytest.raises(CheckError, match="action differs"):
        check_policy_determinism(Forgetful(), s, None, (), seed=0)
    with pytest.raises(CheckError, match="memory is not picklable: Opaque cannot be pickled"):
        check_policy_determinism(Secretive(), s, None, (), seed=0)


def test_check_replay_reproduces_and_catches_tampering() -> None:
    k = kitchen(LAYOUTS["u_shaped_3"])
    result = run_episode(k, make_policy("greedy", k, {}), 2, record=True)
    assert result.trajectory is not None
    final = check_replay(k, 2, result.trajectory, result.digest)
    assert final.done and final.tick == result.timesteps
    tampered = [dict(r) for r in result.trajectory]
    i = next(i for i, r in enumerate(tampered) if r["robot_action"] != "stay")
    tampered[i]["robot_action"] = "stay"
    with pytest.raises(CheckError, match=r"replay diverged|different digest"):
        check_replay(k, 2, tampered, result.digest)
    with pytest.raises(CheckError, match="different digest"):
        check_replay(k, 2, result.trajectory, "0" * 64)
