"""Power by simulation: participants who keep their traits, counted in the stated direction.

Planted: a robot that never moves (the human does everything, and nothing changes out of its
sight but the grill) against the greedy robot, so the KB gap is lower with the idle robot. Null:
two layouts that are the same kitchen under two names. The pool is played in this process so
the test's own planner is registered.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from steakhouse.agents.base import Decision
from steakhouse.agents.humans import Population, Trait
from steakhouse.agents.registry import register
from steakhouse.analysis.power import Direction, icc1, simulate_power, wilson
from steakhouse.bots.power import Condition, PowerDesign, as_pool, build_pool, participant_humans, pool_jobs
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import Action

SLOW = Population("slow", (Trait("k", 2.0, 1.5),))  # people who differ a lot in speed


class Idle:
    name = "idle"

    def initial_memory(self, state: Any) -> None:
        return None

    def decide(self, state: Any, memory: Any, events: Any, rng: Any, budget: Any = None) -> Decision:
        return Decision(Action.STAY, None)


def _design(population: Population, response: tuple[Trait, ...] = ()) -> PowerDesign:
    island = resolve_layout("island_1")
    twin = replace(island, name="island_twin")
    conditions = tuple(
        Condition(planner, layout, (), 60) for planner in ("greedy", "idle") for layout in (island, twin)
    )
    return PowerDesign("planted", conditions, population=population, response=response, responding="idle")


@pytest.fixture(scope="module")
def pool() -> list[dict[tuple[str, ...], dict[str, Any]]]:
    register("idle", lambda kitchen, params: Idle())
    people = build_pool(_design(SLOW, (Trait("k", 0.0, 1.0),)), size=10, seed=5, workers=1)
    assert all(len(p.cells) == 4 for p in people)
    return as_pool(people)


def test_a_planted_effect_counts_only_in_its_direction_and_a_null_factor_stays_near_alpha(pool: list) -> None:
    factors, dvs = ("planner", "layout"), ("kb_gap_mean",)
    stated = Direction("idle", "greedy", dvs, None)
    found = simulate_power(
        pool, factors, dvs, [4, 10], sims=60, alpha=0.05, rng=np.random.default_rng(1), direction=stated, replicates=6
    ).to_json_dict()
    planner = found["effects"]["kb_gap_mean planner"]
    assert planner["10"]["power"] >= 0.9 and planner["10"]["power"] >= planner["4"]["power"]
    assert found["directions"]["kb_gap_mean planner"] == "idle < greedy"
    layout = found["effects"]["kb_gap_mean layout"]["10"]
    assert layout["power"] <= 0.2 and found["directions"]["kb_gap_mean layout"] == "two-sided"
    # The pool's error widens the interval; the Monte Carlo one alone is inside it.
    assert layout["ci"][0] <= layout["ci_mc"][0] and layout["ci"][1] >= layout["ci_mc"][1]
    # Stated the other way round, the same effect is (almost) never "found".
    reversed_ = Direction("greedy", "idle", dvs, None)
    against = simulate_power(
        pool, factors, dvs, [10], sims=30, alpha=0.05, rng=np.random.default_rng(1), direction=reversed_, replicates=3
    ).to_json_dict()
    assert against["effects"]["kb_gap_mean planner"]["10"]["power"] <= 0.05
    assert against["effects"]["kb_gap_mean planner | layout=island_1"]["10"]["power"] <= 0.05


def test_traits_kept_across_trials_make_a_participant_s_cells_correlate(pool: list) -> None:
    icc = icc1(pool, "human_actions")
    assert icc is not None and icc > 0.3  # speed is the participant's, in every cell
    same = build_pool(_design(Population("slow", (Trait("k", 2.0, 0.0),))), size=6, seed=5, workers=1)
    flat = icc1(as_pool(same), "human_actions")
    assert flat is not None and flat < icc  # no spread in the trait: less between people


def test_a_participant_draws_its_traits_once_and_its_planner_response_averages_zero() -> None:
    design = _design(SLOW, (Trait("k", 0.0, 2.0),))
    first = participant_humans(design, 3, seed=9)
    assert first == participant_humans(design, 3, seed=9)  # a pure function of seed and index
    assert first != participant_humans(design, 4, seed=9)
    gaps = []
    for i in range(200):
        humans = participant_humans(design, i, seed=9)
        gaps.append(humans["idle"].params_dict["k"] - humans["greedy"].params_dict["k"])
    assert any(g != 0 for g in gaps) and abs(float(np.mean(gaps))) < 0.4
    _, jobs = pool_jobs(design, 3, seed=9)
    assert len(jobs) == 3 * 4 and len({job[2] for job in jobs}) == len(jobs)  # distinct episode seeds
    with pytest.raises(ValueError, match="no trait 'tau'"):
        _design(SLOW, (Trait("tau", 0.0, 1.0),))


def test_bad_requests_are_refused(pool: list) -> None:
    with pytest.raises(ValueError, match="at most the pool"):
        simulate_power(
            pool, ("planner", "layout"), ("kb_gap_mean",), [40], sims=2, alpha=0.05, rng=np.random.default_rng(0)
        )
    with pytest.raises(ValueError, match="alpha"):
        simulate_power(
            pool, ("planner", "layout"), ("kb_gap_mean",), [4], sims=2, alpha=2.0, rng=np.random.default_rng(0)
        )


def test_wilson_interval() -> None:
    lo, hi = wilson(0, 20)
    assert lo == 0.0 and 0.15 < hi < 0.17
    lo, hi = wilson(10, 20)
    assert lo < 0.5 < hi and abs((lo + hi) / 2 - 0.5) < 1e-12


def test_the_study_states_the_direction_and_the_paper_s_is_the_default() -> None:
    from steakhouse.cli.power import direction_of
    from steakhouse.repo import STUDIES_DIR
    from steakhouse.study.config import parse_study_text
    from steakhouse.study.errors import StudyError

    text = (STUDIES_DIR / "paper_2x2.toml").read_text(encoding="utf-8")
    paper = parse_study_text(text)
    assert direction_of(paper) == Direction("fov_aware", "baseline", ("kb_gap_mean", "interruptions"), "u_shaped_3")
    own = '[hypotheses]\nlower = "baseline"\nthan = "fov_aware"\ndvs = ["interruptions"]\nlarger_in = "island_1"\n'
    stated = parse_study_text(text.replace("[questionnaire]", own + "\n[questionnaire]"))
    assert direction_of(stated) == Direction("baseline", "fov_aware", ("interruptions",), "island_1")
    assert stated.config_hash() != paper.config_hash()
    # A study that does not state hypotheses keeps the hash it had before the table existed.
    assert "hypotheses" not in paper.canonical_json()
    with pytest.raises(StudyError, match=r"hypotheses\.lower: 'greedy' is not a planner level"):
        parse_study_text(text.replace("[questionnaire]", '[hypotheses]\nlower = "greedy"\n\n[questionnaire]'))
