"""A pilot's model participants as simulated humans: which models a frame-based participant can
play, its traits drawn once, its own narrower cone and its random picks."""

from __future__ import annotations

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.humans import Population, Trait, make_human
from steakhouse.bots.frame_human import FrameHuman, frame_human, participant_human
from steakhouse.bots.mind import ModelMind, narrowed
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.perception.fov import FovConfig


def test_models_a_pilot_can_play_and_the_ones_it_refuses() -> None:
    assert frame_human(make_human("greedy"), 0.1) == FrameHuman(noise=0.1)
    assert frame_human(make_human("epsilon", {"epsilon": 0.3}), 0.1) == FrameHuman(epsilon=0.3)
    mismatch = frame_human(make_human("mismatch", {"fov_degrees": 90, "kb_delay": 6}), 0.1)
    assert mismatch == FrameHuman(fov_degrees=90.0, kb_delay=6)
    for name in ("slow", "boltzmann", "forgetful"):
        with pytest.raises(ValueError, match="steakhouse power"):
            frame_human(make_human(name), 0.1)


def test_a_participant_draws_its_traits_once_from_the_population() -> None:
    population = Population("mismatch", (Trait("fov_degrees", 100.0, 20.0), Trait("kb_delay", 3.0, 2.0)))
    first = participant_human(population, 7, 0.1)
    assert first == participant_human(population, 7, 0.1)
    drawn = {participant_human(population, s, 0.1) for s in range(20)}
    assert len(drawn) > 5 and all(h.fov_degrees is not None and h.kb_delay is not None for h in drawn)


def test_a_narrower_cone_drops_what_lies_outside_it() -> None:
    frame = {
        "human": {"pos": [2, 2], "facing": [1, 0]},
        "visible": [{"pos": [2, 2]}, {"pos": [4, 2]}, {"pos": [4, 4]}, {"pos": [3, 0]}],
        "robot": {"pos": [4, 4], "holding": None},
    }
    seen = narrowed(frame, FovConfig(degrees=30))
    assert [t["pos"] for t in seen["visible"]] == [[2, 2], [4, 2]]  # its own tile and straight ahead
    assert seen["robot"] is None
    assert narrowed(frame, FovConfig(degrees=180))["robot"] == frame["robot"]


def test_epsilon_one_always_picks_at_random_among_the_offered() -> None:
    k = kitchen(resolve_layout("island_1"), FovConfig(), 3)
    mind = ModelMind(k, make_rng(3, "participant", 1), epsilon=1.0)
    offered = ["pickup_meat", "pickup_onion", "pickup_plate"]
    choice = mind.decide(1, None, None, offered)
    assert choice is not None and choice.kind == "subtask" and choice.value in offered
    assert mind.random_pick == choice.value
    with pytest.raises(ValueError, match="epsilon"):
        ModelMind(k, make_rng(3, "participant", 1), epsilon=1.5)
