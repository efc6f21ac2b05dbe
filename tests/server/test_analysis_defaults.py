"""The dashboard's default ANOVA factors follow the study: its within factors that vary."""

from __future__ import annotations

from steakhouse.server.services.analysis import default_within
from steakhouse.study.config import load_study

from tests.study.test_study_view import study
from tests.utils.server import REPO


def test_default_factors_are_the_within_factors_that_vary() -> None:
    assert default_within(None) == ["planner", "layout"]
    # tests/study/test_study_view.py's study: two planners, one layout.
    assert default_within(study()) == ["planner"]
    assert default_within(study(top='view = "first_person"')) == ["planner"]
    assert default_within(study(between='[between]\nview = ["top_down", "first_person"]')) == ["planner"]
    assert default_within(study(factors='view = ["top_down", "first_person"]')) == ["planner", "view"]
    assert default_within(load_study(REPO / "studies" / "first_person.toml")) == ["view"]
    assert default_within(load_study(REPO / "studies" / "paper_2x2.toml")) == ["planner", "layout"]
    assert default_within(load_study(REPO / "studies" / "demo.toml")) == ["layout"]
