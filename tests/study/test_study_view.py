"""The participant's view in the study config: one view for all, or a within / between factor."""

from __future__ import annotations

from collections import Counter

import pytest
from steakhouse.study.check import check_study
from steakhouse.study.config import StudyConfig, parse_study_text
from steakhouse.study.counterbalance import choose_order, condition_orders, order_key
from steakhouse.study.errors import StudyError

BASE = """
slug = "v"
title = "v"
consent = "c"
instructions = "i"
{top}
[factors]
planner = ["fov_aware", "baseline"]
layout = ["island_1"]
{factors}
{between}
[completion]
code = "CODE1"
"""


def study(top: str = "", factors: str = "", between: str = "") -> StudyConfig:
    return parse_study_text(BASE.format(top=top, factors=factors, between=between))


def test_default_is_top_down_and_labels_do_not_change() -> None:
    config = study()
    assert config.view_factor is None
    assert [c.label for c in config.conditions] == ["fov_aware/island_1", "baseline/island_1"]
    assert {config.view_of(c) for c in config.conditions} == {"top_down"}


def test_study_wide_view_applies_to_every_condition() -> None:
    config = study(top='view = "first_person"\nremember_seen = true')
    assert config.remember_seen is True
    assert {config.view_of(c) for c in config.conditions} == {"first_person"}
    assert [c.label for c in config.conditions] == ["fov_aware/island_1", "baseline/island_1"]


def test_within_view_multiplies_the_cells_and_is_counterbalanced() -> None:
    config = study(factors='view = ["top_down", "first_person"]')
    assert config.view_factor == "within"
    labels = [c.label for c in config.conditions]
    assert labels == [
        "fov_aware/island_1/top_down",
        "fov_aware/island_1/first_person",
        "baseline/island_1/top_down",
        "baseline/island_1/first_person",
    ]
    orders = condition_orders(config)
    assert len(orders) == 4  # a balanced Latin square over the four cells
    for position in range(4):
        assert Counter(config.view_of(order[position]) for order in orders) == {"top_down": 2, "first_person": 2}


def test_between_view_gives_each_order_once_per_level_interleaved() -> None:
    config = study(between='[between]\nview = ["top_down", "first_person"]')
    assert config.view_factor == "between"
    assert len(config.conditions) == 2  # a participant plays the within cells only
    orders = condition_orders(config)
    assert len(orders) == 2 * 2
    for order in orders:
        assert len({c.view for c in order}) == 1  # one view for all of a participant's trials
    assert [order[0].view for order in orders] == ["top_down", "first_person"] * 2
    assert len({order_key(o) for o in orders}) == 4
    # Fewest-first assignment alternates the levels as participants arrive.
    counts = [0] * len(orders)
    given = []
    for _ in range(8):
        i = choose_order(counts)
        counts[i] += 1
        given.append(orders[i][0].view)
    assert given == ["top_down", "first_person"] * 4


@pytest.mark.parametrize(
    ("top", "factors", "between", "message"),
    [
        ('view = "top_down"', 'view = ["first_person"]', "", "the view is set twice (view and factors.view)"),
        ("", 'view = ["first_person"]', '[between]\nview = ["top_down"]', "factors.view and between.view"),
        ("", 'view = ["top_down", "top_down"]', "", "factors.view: levels must be unique, repeated: top_down"),
        ('view = "3d"', "", "", "view: Input should be 'top_down' or 'first_person'"),
        ("", "", '[between]\nview = ["vr"]', "between.view[0]: Input should be"),
        ("", "", "[between]\nview = []", "between.view: "),
    ],
)
def test_bad_view_settings_are_named(top: str, factors: str, between: str, message: str) -> None:
    with pytest.raises(StudyError) as err:
        study(top, factors, between)
    assert any(message in problem for problem in err.value.problems), err.value.problems


def test_remember_seen_without_a_first_person_trial_is_warned_about() -> None:
    def warnings(config: StudyConfig) -> list[str]:
        planners = ["fov_aware", "baseline"]
        return check_study(config, source="s.toml", layout_names={"island_1"}, planner_names=planners).warnings

    assert warnings(study(top="remember_seen = true")) == [
        "s.toml: remember_seen: no trial of this study is first person, so it has no effect"
    ]
    assert warnings(study(top='remember_seen = true\nview = "first_person"')) == []
    assert warnings(study(top="remember_seen = true", between='[between]\nview = ["top_down", "first_person"]')) == []


def test_the_dashboard_analyses_a_between_subject_view_as_a_between_factor() -> None:
    from steakhouse.server.services.analysis import default_between, default_within

    config = study(between='[between]\nview = ["top_down", "first_person"]')
    within = default_within(config)
    assert within == ["planner"]
    assert default_between(config, within) == ["view"]
    assert default_between(study(), ["planner"]) == []
    assert default_between(config, ["planner", "view"]) == []  # asked for as within: not both
