"""The one place randomness is made. Every stream is a pure function of (seed, stream, tick),
so any tick of a trial can be replayed without replaying the RNG draws before it."""

from __future__ import annotations

import numpy as np

# participant: model participants (bots/); kitchen: generated layouts (domain/kitchen_gen.py)
STREAMS = {"human": 1, "robot": 2, "episode": 3, "participant": 4, "kitchen": 5}


def make_rng(seed: int, stream: str = "episode", tick: int = 0) -> np.random.Generator:
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, STREAMS[stream], tick])))


def derived_rng(seed: int) -> np.random.Generator:
    """A generator from a seed drawn off another stream's generator (e.g. one per planner round,
    shared by the trajectories that must see the same random numbers)."""
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    return np.random.Generator(np.random.PCG64(seed))
