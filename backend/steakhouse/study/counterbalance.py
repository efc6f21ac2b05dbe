"""Condition orders and the choice of an order for a new participant.

`latin_square` gives a balanced Latin square (Williams design): every condition takes every
position equally often and every condition directly follows every other equally often. For an
even number of conditions that takes n orders; for an odd number, n orders plus their reverses.
`permutations` gives all n! orders. A between-subject factor (`[between] view`) multiplies the
orders: every order once per level, interleaved (order 0 at each level, then order 1, ...), so
the fewest-filled choice below alternates the levels as participants arrive and balances orders
within each level.

The choice is a pure function of the per-order counts, so it is deterministic given the database
state those counts come from; the caller makes it safe under concurrency by counting and
inserting inside one serialised transaction.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from itertools import permutations

from steakhouse.study.config import Condition, StudyConfig


def balanced_latin_square(n: int) -> list[list[int]]:
    """Rows of condition indices 0..n-1; n rows when n is even, 2n when odd."""
    if n < 1:
        raise ValueError("need at least one condition")
    # First row 0, 1, n-1, 2, n-2, ...; row r adds r to each entry (mod n).
    first = [0] + [((k + 1) // 2 if k % 2 else n - k // 2) % n for k in range(1, n)]
    rows = [[(c + r) % n for c in first] for r in range(n)]
    if n % 2 and n > 1:
        rows += [list(reversed(row)) for row in rows]
    return rows


def condition_orders(config: StudyConfig) -> list[tuple[Condition, ...]]:
    """The orders this study counterbalances over, as tuples of conditions."""
    conds = config.conditions
    if config.counterbalance == "permutations":
        within = [tuple(conds[i] for i in perm) for perm in permutations(range(len(conds)))]
    else:
        within = [tuple(conds[i] for i in row) for row in balanced_latin_square(len(conds))]
    if config.between is None:
        return within
    return [tuple(replace(c, view=level) for c in order) for order in within for level in config.between.view]


def order_key(order: Sequence[Condition]) -> str:
    """A text key for an order, equal across config versions that share the order."""
    return "|".join(c.label for c in order)


def choose_order(counts: Sequence[int]) -> int:
    """The index of the order with the fewest counted participants; ties go to the lowest index."""
    if not counts:
        raise ValueError("no orders to choose from")
    return min(range(len(counts)), key=lambda i: (counts[i], i))
