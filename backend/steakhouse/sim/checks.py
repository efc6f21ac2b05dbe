"""Environment checkers, shipped with the engine (in the spirit of Gymnasium's env_checker).

The engine promises: a step is a pure function of (state, joint action); states are immutable,
hashable and survive a JSON round trip exactly; a robot decision is a pure function of its
inputs; an episode is a pure function of its seed. These helpers check those promises on any
layout, state or policy and raise `CheckError` (an AssertionError) naming what broke. The tests
use them, and so can a researcher who adds a layout or a planner.
"""

from __future__ import annotations

import json
import pickle
from collections.abc import Mapping, Sequence
from dataclasses import FrozenInstanceError
from typing import Any

import numpy as np

from steakhouse.agents.base import Decision, RobotPolicy
from steakhouse.agents.context import Kitchen
from steakhouse.domain.layout import Layout
from steakhouse.domain.rules import Event, step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import ACTIONS, Action, WorldState, initial_state, state_digest
from steakhouse.sim.episode import EpisodeResult, run_episode
from steakhouse.sim.replay import replay


class CheckError(AssertionError):
    """An engine promise does not hold; the message says which and where."""


def _fail(message: str) -> None:
    raise CheckError(message)


def check_state(state: WorldState) -> None:
    """Immutable, hashable, JSON round trip exact, and a digest that survives the round trip."""
    try:
        hash(state)
    except TypeError as exc:
        _fail(f"state at tick {state.tick} is not hashable: {exc}")
    try:
        state.tick = state.tick  # type: ignore[misc]
    except (FrozenInstanceError, AttributeError):
        pass
    else:
        _fail("WorldState can be mutated in place")
    text = json.dumps(state.to_dict())
    again = WorldState.from_dict(json.loads(text))
    if again != state:
        _fail(f"JSON round trip changed the state at tick {state.tick}: {state} -> {again}")
    if hash(again) != hash(state) or state_digest(again) != state_digest(state):
        _fail(f"JSON round trip changed the hash or digest at tick {state.tick}")


def check_step_determinism(
    layout: Layout, state: WorldState, actions: tuple[Action, Action]
) -> tuple[WorldState, tuple[Event, ...]]:
    """Step the same (state, actions) twice: same result, input untouched, result a valid state."""
    before = state.to_dict()
    first = step(layout, state, actions)
    second = step(layout, state, actions)
    if state.to_dict() != before:
        _fail(f"step changed its input state at tick {state.tick}")
    if first != second:
        _fail(f"step is not deterministic at tick {state.tick} with {actions}: {first} != {second}")
    after, events = first
    if after.tick != state.tick + 1:
        _fail(f"step moved the tick from {state.tick} to {after.tick}")
    if not isinstance(events, tuple) or not all(isinstance(e, Event) for e in events):
        _fail("step must return its events as a tuple of Event")
    check_state(after)
    return first


def random_walk(
    layout: Layout, rng: np.random.Generator, steps: int, state: WorldState | None = None
) -> list[WorldState]:
    """States visited under uniformly random joint actions (every step determinism-checked)."""
    state = state or initial_state(layout)
    check_state(state)
    states = [state]
    for _ in range(steps):
        h, r = rng.integers(len(ACTIONS), size=2)
        state, _ = check_step_determinism(layout, state, (ACTIONS[int(h)], ACTIONS[int(r)]))
        states.append(state)
    return states


def _same(a: Any, b: Any) -> bool:
    # Memory is any picklable value; compare by value, falling back to its pickle for numpy contents.
    try:
        equal = a == b
        if isinstance(equal, bool):
            return equal
    except (TypeError, ValueError):
        pass
    return pickle.dumps(a) == pickle.dumps(b)


def check_policy_determinism(
    policy: RobotPolicy,
    state: WorldState,
    memory: Any,
    events: tuple[Event, ...],
    seed: int,
) -> Decision:
    """Decide twice from the same inputs and RNG stream: same action and memory; memory picklable."""
    first = policy.decide(state, memory, events, make_rng(seed, "robot", state.tick))
    second = policy.decide(state, memory, events, make_rng(seed, "robot", state.tick))
    if first.action != second.action:
        _fail(f"{policy.name}: action differs between two identical decisions at tick {state.tick}")
    if not _same(first.memory, second.memory):
        _fail(f"{policy.name}: memory differs between two identical decisions at tick {state.tick}")
    try:
        restored = pickle.loads(pickle.dumps(first.memory))
    except Exception as exc:  # any pickling failure is the finding
        _fail(f"{policy.name}: memory is not picklable: {exc}")
    if not _same(restored, first.memory):
        _fail(f"{policy.name}: memory does not survive pickling")
    return first


def check_episode_determinism(kitchen: Kitchen, policy: RobotPolicy, seed: int, **kwargs: Any) -> EpisodeResult:
    """Run one episode twice: identical digests and summaries (apart from timing)."""
    a = run_episode(kitchen, policy, seed, **kwargs)
    b = run_episode(kitchen, policy, seed, **kwargs)
    if a.digest != b.digest:
        _fail(f"{kitchen.layout.name} seed {seed}: two runs of one episode differ")
    timing = {"decision_ms_p50", "decision_ms_p95", "decision_ms_max"}
    sa = {k: v for k, v in a.summary().items() if k not in timing}
    sb = {k: v for k, v in b.summary().items() if k not in timing}
    if sa != sb:
        _fail(f"{kitchen.layout.name} seed {seed}: summaries differ: {sa} != {sb}")
    return a


def check_replay(
    kitchen: Kitchen,
    seed: int,
    rows: Sequence[Mapping[str, Any]],
    digest: str | None = None,
    *,
    perfect_kb: bool = False,
    check_human: bool = False,
) -> WorldState:
    """Replay recorded tick rows (run_episode(record=True), a trial's events) with the one
    replayer: the rows must be JSON, every stored digest and KB must be reproduced, and, given
    the episode's digest, the chain over the replayed ticks must match. Returns the final state.

    `check_human` also re-derives each human action from its subtask: right for a live trial's
    rows, not for a simulated human's (its tie-breaks draw from the same stream first)."""
    try:
        json.dumps(list(rows))
    except (TypeError, ValueError) as exc:
        _fail(f"rows are not JSON: {exc}")
    if not rows:
        _fail("no rows to replay")
    result = replay(kitchen, seed, rows, perfect_kb=perfect_kb, check_human=check_human)
    if not result.ok:
        first = result.mismatches[0]
        _fail(f"replay diverged at tick {first.tick}: {first.what} {first.found!r} != {first.expected!r}")
    if len(result.ticks) != len(rows):
        _fail(f"replayed {len(result.ticks)} of {len(rows)} rows")
    if digest is not None and result.digest != digest:
        _fail("the replayed ticks hash to a different digest than the episode's")
    return result.final


__all__ = [
    "CheckError",
    "check_episode_determinism",
    "check_policy_determinism",
    "check_replay",
    "check_state",
    "check_step_determinism",
    "random_walk",
]
