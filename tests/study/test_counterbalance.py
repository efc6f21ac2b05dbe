"""Counterbalancing: balanced Latin squares, permutations, and the fewest-first choice."""

from __future__ import annotations

import math
from collections import Counter

import pytest
from steakhouse.study.config import parse_study_text
from steakhouse.study.counterbalance import (
    balanced_latin_square,
    choose_order,
    condition_orders,
    order_key,
)


@pytest.mark.parametrize("n", range(1, 9))
def test_balanced_latin_square_properties(n: int) -> None:
    rows = balanced_latin_square(n)
    assert len(rows) == (n if n % 2 == 0 or n == 1 else 2 * n)
    for row in rows:
        assert sorted(row) == list(range(n))
    # Every condition in every position equally often.
    for col in range(n):
        counts = Counter(row[col] for row in rows)
        assert set(counts) == set(range(n)) and len(set(counts.values())) == 1
    # Every ordered pair of distinct conditions adjacent equally often (first-order carryover).
    pairs = Counter((row[i], row[i + 1]) for row in rows for i in range(n - 1))
    if n > 1:
        assert len(pairs) == n * (n - 1)
        assert len(set(pairs.values())) == 1


STUDY = """
slug = "cb"
title = "cb"
consent = "c"
instructions = "i"
counterbalance = "{scheme}"
[factors]
planner = ["fov_aware", "baseline"]
layout = ["u_shaped_3", "island_1"]
[completion]
code = "CODE1"
"""


def test_condition_orders_cover_each_condition_once() -> None:
    config = parse_study_text(STUDY.format(scheme="latin_square"))
    orders = condition_orders(config)
    assert len(orders) == 4
    for order in orders:
        assert sorted(c.label for c in order) == sorted(c.label for c in config.conditions)
    assert len({order_key(o) for o in orders}) == 4


def test_permutations_when_asked() -> None:
    config = parse_study_text(STUDY.format(scheme="permutations"))
    orders = condition_orders(config)
    assert len(orders) == math.factorial(4)
    assert len({order_key(o) for o in orders}) == len(orders)


def test_choose_order_takes_the_fewest_and_breaks_ties_low() -> None:
    assert choose_order([2, 1, 1, 3]) == 1
    assert choose_order([0, 0, 0]) == 0
    assert choose_order([5, 5, 4]) == 2
    with pytest.raises(ValueError):
        choose_order([])
