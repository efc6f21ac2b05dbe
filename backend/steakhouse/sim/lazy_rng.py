"""A seeded generator made only when something draws from it.

`make_rng(seed, stream, tick)` costs about 23 µs (SeedSequence, PCG64, Generator), more than
the rest of a server tick's human move; most moves draw nothing (one best step, no partner in
the way). `lazy_rng` stands in for the generator and builds the very same one at the first
draw, so every draw, and so every replayed action, is what `make_rng` would have given.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from steakhouse.domain.seeding import make_rng


class _LazyRng:
    __slots__ = ("_args", "_rng")

    def __init__(self, seed: int, stream: str, tick: int) -> None:
        self._args = (seed, stream, tick)
        self._rng: np.random.Generator | None = None

    def __getattr__(self, name: str) -> Any:
        rng = self._rng
        if rng is None:
            rng = self._rng = make_rng(*self._args)
        return getattr(rng, name)


def lazy_rng(seed: int, stream: str, tick: int) -> np.random.Generator:
    """make_rng(seed, stream, tick), built at its first use (the same draws)."""
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    return cast(np.random.Generator, _LazyRng(seed, stream, tick))
