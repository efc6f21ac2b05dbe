"""Study config validation: the shipped studies, unknown keys, clear file+field errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from steakhouse.domain.layout import available_layouts
from steakhouse.study.check import check_study, load_study_dir
from steakhouse.study.config import load_study, parse_study_text
from steakhouse.study.errors import StudyError
from steakhouse.study.questionnaires import NASA_TLX, answer_problems

from tests.utils.studies import MINIMAL

REPO = Path(__file__).resolve().parents[2]
LAYOUTS = frozenset(available_layouts())
ALL_PLANNERS = ("greedy", "fov_aware", "baseline")


def problems_of(text: str, source: str = "mini.toml") -> list[str]:
    with pytest.raises(StudyError) as info:
        parse_study_text(text, source=source)
    return info.value.problems


def test_paper_study_is_the_papers_design() -> None:
    config = load_study(REPO / "studies" / "paper_2x2.toml")
    assert config.slug == "paper_2x2"
    assert config.factors.planner == ("fov_aware", "baseline")
    assert config.factors.layout == ("u_shaped_3", "island_1")
    assert config.fov_degrees == 120
    assert config.kb_delay == 3
    assert config.practice is not None and config.practice.layout == "practice"
    assert config.counterbalance == "latin_square"
    assert [c.label for c in config.conditions] == [
        "fov_aware/u_shaped_3",
        "fov_aware/island_1",
        "baseline/u_shaped_3",
        "baseline/island_1",
    ]
    # Both planners get the same parameters and budget (only the human model differs).
    assert config.planner_params("fov_aware") == config.planner_params("baseline")
    assert config.planner_params("fov_aware")["budget_ms"] > 0


def test_shipped_studies_pass_the_engine_check() -> None:
    studies = load_study_dir(REPO / "studies", layout_names=LAYOUTS, planner_names=ALL_PLANNERS)
    assert {s.config.slug for s in studies} >= {"paper_2x2", "demo"}
    assert all(not s.warnings for s in studies)


def test_minimal_config_gets_documented_defaults() -> None:
    config = parse_study_text(MINIMAL)
    assert (config.tick_hz, config.fov_degrees, config.kb_delay) == (4.0, 120.0, 3)
    assert config.questionnaire.preset == "likert"
    assert config.practice is None


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        ("kb_dealy = 3", "kb_dealy"),
        ("[practice]\nlayout = 'practice'\nlayot = 'x'", "practice.layot"),
        ("[completion2]\ncode = 'x'", "completion2"),
    ],
)
def test_unknown_keys_are_errors_naming_file_and_field(extra: str, field: str) -> None:
    problems = problems_of(MINIMAL.replace("[factors]", extra + "\n[factors]", 1))
    assert any(p.startswith(f"mini.toml: {field}: unknown key") for p in problems), problems


def test_unknown_key_suggests_the_near_miss() -> None:
    problems = problems_of(MINIMAL.replace("[factors]", "kb_dealy = 3\n[factors]"))
    assert "did you mean 'kb_delay'" in problems[0]


def test_every_problem_is_reported_at_once() -> None:
    text = MINIMAL.replace('title = "Mini"\n', "tick_hz = 0\n")
    problems = problems_of(text)
    assert "mini.toml: title: required key is missing" in problems
    assert any(p.startswith("mini.toml: tick_hz:") for p in problems)


def test_bad_values_name_their_field() -> None:
    assert any("factors.layout" in p for p in problems_of(MINIMAL.replace('["island_1"]', "[]")))
    dup = MINIMAL.replace('["island_1"]', '["island_1", "island_1"]')
    assert any("repeated: island_1" in p for p in problems_of(dup))
    assert any("completion.code" in p for p in problems_of(MINIMAL.replace('"MINI1"', '"a b"')))


def test_planner_parameters_must_be_scalars_of_a_level() -> None:
    nested = MINIMAL + "[planners.greedy]\ndepth = [1, 2]\n"
    assert any("planners.greedy.depth" in p for p in problems_of(nested))
    stray = MINIMAL + "[planners.fov_aware]\ndepth = 3\n"
    assert any("not a planner level" in p for p in problems_of(stray))


def test_toml_syntax_error_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text('slug = "x\n')
    with pytest.raises(StudyError) as info:
        load_study(path)
    assert info.value.problems[0].startswith(f"{path}: not valid TOML")


def test_unknown_layout_and_planner_fail_the_engine_check() -> None:
    config = parse_study_text(MINIMAL.replace('["island_1"]', '["island_9"]').replace('["greedy"]', '["fov_awre"]'))
    with pytest.raises(StudyError) as info:
        check_study(config, source="s.toml", layout_names=LAYOUTS, planner_names=ALL_PLANNERS)
    text = "\n".join(info.value.problems)
    assert "s.toml: factors.layout[0]: unknown layout 'island_9'" in text
    assert "s.toml: factors.planner[0]: unknown planner 'fov_awre'" in text


def test_a_planner_the_engine_lacks_is_an_error_never_a_substitute() -> None:
    config = parse_study_text(MINIMAL.replace('["greedy"]', '["fov_aware", "baseline"]'))
    with pytest.raises(StudyError) as info:
        check_study(config, source="s.toml", layout_names=LAYOUTS, planner_names=["greedy"])
    assert info.value.problems == [
        "s.toml: factors.planner[0]: unknown planner 'fov_aware' (the engine has: greedy)",
        "s.toml: factors.planner[1]: unknown planner 'baseline' (the engine has: greedy)",
    ]


def test_config_hash_ignores_formatting_but_not_content() -> None:
    a = parse_study_text(MINIMAL)
    b = parse_study_text("# comment\n" + MINIMAL.replace('title = "Mini"', 'title   =   "Mini"'))
    c = parse_study_text(MINIMAL.replace('"Mini"', '"Other"'))
    assert a.config_hash() == b.config_hash() != c.config_hash()


def test_questionnaire_answers_are_checked_against_items() -> None:
    config = parse_study_text(
        MINIMAL
        + '[questionnaire]\npreset = "nasa_tlx"\n'
        + '[[questionnaire.items]]\nid = "note"\nprompt = "Notes"\nkind = "text"\n'
        + "required = false\nmax_length = 5\n"
    )
    items = config.questionnaire.all_items
    assert [i.id for i in items[:6]] == [i.id for i in NASA_TLX]
    good = {i.id: 50 for i in NASA_TLX}
    assert answer_problems(items, good) == {}
    assert answer_problems(items, {**good, "note": "short"}) == {}
    bad = {**good, "tlx_mental": 101, "tlx_effort": 52, "tlx_physical": True, "note": "too long"}
    del bad["tlx_temporal"]
    bad["extra"] = 1
    problems = answer_problems(items, bad)
    assert set(problems) == {
        "tlx_mental",
        "tlx_effort",
        "tlx_physical",
        "tlx_temporal",
        "note",
        "extra",
    }
    assert problems["tlx_temporal"] == "required"
    assert problems["extra"] == "unknown item"


def test_questionnaire_item_ids_must_not_clash_with_the_preset() -> None:
    text = MINIMAL + '[[questionnaire.items]]\nid = "trust"\nprompt = "again"\n'
    assert any("must be unique" in p and "trust" in p for p in problems_of(text))


@pytest.mark.parametrize(("kb_delay", "ok"), [(0, False), (1, True), (100, True), (101, False)])
def test_kb_delay_is_decided_once_at_the_edge(kb_delay: int, ok: bool) -> None:
    # One rule for every consumer (engine, planners, model participants): at least 1 tick, so no
    # consumer clamps or refuses a value the schema accepted.
    text = MINIMAL.replace("[factors]", f"kb_delay = {kb_delay}\n[factors]", 1)
    if ok:
        assert parse_study_text(text, source="mini.toml").kb_delay == kb_delay
    else:
        assert any(p.startswith("mini.toml: kb_delay:") for p in problems_of(text))
