"""The simulated humans of agents/humans/: each reduces to the greedy human bit for bit at its
greedy value, differs from it at a non-trivial level, replays by seed, and refuses bad input."""

from __future__ import annotations

import pickle
from collections import Counter
from typing import Any

import numpy as np
import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.humans import Population, human_names, make_human, parse_population
from steakhouse.agents.humans.boltzmann import BoltzmannHuman
from steakhouse.agents.humans.forgetful import UNKNOWN
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import initial_state
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import make_config, run_one

LAYOUTS = ("island_1", "u_shaped_3")
GREEDY_EQUIVALENT: list[tuple[str, dict[str, Any]]] = [
    ("greedy", {}),
    ("boltzmann", {"tau": 0.0}),
    ("boltzmann", {"tau": 1e-3}),  # tau -> 0: exp(-1/tau) underflows, the model is greedy
    ("epsilon", {"epsilon": 0.0}),
    ("mismatch", {"fov_degrees": 120, "kb_delay": 3}),  # the robot's own values
    ("forgetful", {"forget_after": "inf"}),
    ("slow", {"k": 1}),
]
NON_TRIVIAL: list[tuple[str, dict[str, Any]]] = [
    ("boltzmann", {"tau": 1.0}),
    ("epsilon", {"epsilon": 0.3}),
    ("mismatch", {"fov_degrees": 90}),
    ("mismatch", {"kb_delay": 6}),
    ("forgetful", {"forget_after": 10}),
    ("slow", {"k": 2}),
]


def episode(layout: str, name: str, params: dict[str, Any], seed: int = 0, record: bool = False) -> EpisodeResult:
    return run_one(resolve_layout(layout), make_config("greedy", human=make_human(name, params)), seed, record=record)


@pytest.mark.parametrize(("name", "params"), GREEDY_EQUIVALENT)
def test_at_its_greedy_value_a_model_replays_the_greedy_episode(name: str, params: dict[str, Any]) -> None:
    for layout in LAYOUTS:
        for seed in (0, 1):
            assert episode(layout, name, params, seed).digest == episode(layout, "greedy", {}, seed).digest


@pytest.mark.parametrize(("name", "params"), NON_TRIVIAL)
def test_a_model_differs_from_greedy_and_replays_by_seed(name: str, params: dict[str, Any]) -> None:
    runs = [episode(layout, name, params, seed) for layout in LAYOUTS for seed in (0, 1)]
    greedy = [episode(layout, "greedy", {}, seed) for layout in LAYOUTS for seed in (0, 1)]
    assert any(r.digest != g.digest for r, g in zip(runs, greedy, strict=True))
    assert episode(LAYOUTS[0], name, params, 0).digest == runs[0].digest


def test_the_default_episode_is_todays_greedy_one() -> None:
    # RunConfig's default human is greedy: the same episode as before the models existed.
    lay = resolve_layout("island_1")
    assert run_one(lay, make_config("greedy"), 3).digest == episode("island_1", "greedy", {}, 3).digest


def test_boltzmann_draws_follow_its_softmax() -> None:
    k = kitchen(resolve_layout("island_1"))
    human = BoltzmannHuman(k, tau=1.0)
    state = initial_state(k.layout)
    mind = human.initial(state)
    tier = ("pickup_meat",)
    others = ["pickup_onion", "chop_onion"]  # with the KB of the start: progress (-1), pointless (-2)
    assert [human.value(s, mind, state) for s in others] == [-1, -2]
    noise = make_rng(0, "human", 0)
    counts = Counter(human.deviate(tier, others, mind, state, noise) for _ in range(20_000))
    weights = np.array([1.0, np.exp(-1.0), np.exp(-2.0)])
    expected = weights / weights.sum()
    observed = np.array([counts[None], counts["pickup_onion"], counts["chop_onion"]]) / 20_000
    assert np.allclose(observed, expected, atol=0.015)


def test_slow_acts_only_every_kth_tick() -> None:
    rows = episode("island_1", "slow", {"k": 3}, record=True).trajectory
    assert rows
    assert all(r["human_action"] == "stay" for r in rows if r["tick"] % 3)
    assert any(r["human_action"] != "stay" for r in rows if r["tick"] % 3 == 0)


def test_forgetful_entries_go_unknown_and_count_in_the_gap() -> None:
    rows = episode("island_1", "forgetful", {"forget_after": 5}, record=True).trajectory
    assert rows
    assert any(UNKNOWN in r["kb"].values() for r in rows)
    never = episode("island_1", "forgetful", {"forget_after": "inf"}, record=True).trajectory
    assert never and not any(UNKNOWN in r["kb"].values() for r in never)


def test_mismatch_perceives_with_its_own_cone() -> None:
    narrow = episode("island_1", "mismatch", {"fov_degrees": 90}, record=True).trajectory
    modelled = episode("island_1", "greedy", {}, record=True).trajectory
    assert narrow and modelled
    # The rows' FOV is the human's own: the first tick from the same start state sees less.
    assert len(narrow[0]["fov"]) < len(modelled[0]["fov"])


@pytest.mark.parametrize(
    ("name", "params", "message"),
    [
        ("boltzman", {}, "unknown human model 'boltzman' (did you mean 'boltzmann'?)"),
        ("nobody", {}, "unknown human model 'nobody'; known: greedy, boltzmann"),
        ("boltzmann", {"temp": 1}, "human 'boltzmann' has no parameter 'temp'"),
        ("epsilon", {"epsilom": 0.1}, "no parameter 'epsilom' (did you mean 'epsilon'?)"),
        ("greedy", {"tau": 1}, "human 'greedy' has no parameter 'tau'; it takes no parameters"),
        ("epsilon", {"epsilon": 1.5}, "human 'epsilon': epsilon must be in [0, 1], got 1.5"),
        ("epsilon", {"epsilon": "lots"}, "epsilon must be a number, got 'lots'"),
        ("slow", {"k": 1.5}, "human 'slow': k must be a whole number, got 1.5"),
        ("slow", {"k": 0}, "k must be in [1, 100], got 0"),
        ("slow", {"k": "inf"}, "human 'slow': k must be a number, got 'inf'"),
        ("mismatch", {"fov_degrees": 400}, "fov_degrees must be in [1, 360], got 400"),
        ("forgetful", {"forget_after": True}, "forget_after must be a number, got True"),
    ],
)
def test_bad_models_and_parameters_are_refused_clearly(name: str, params: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError) as info:
        make_human(name, params)
    assert message in str(info.value)


def test_specs_are_hashable_picklable_and_complete() -> None:
    spec = make_human("mismatch", {"fov_degrees": 90})
    assert spec.params_dict == {"fov_degrees": 90.0, "kb_delay": None}
    assert pickle.loads(pickle.dumps(spec)) == spec and hash(spec) == hash(make_human("mismatch", {"fov_degrees": 90}))
    assert make_human("forgetful", {"forget_after": float("inf")}).params_dict == {"forget_after": None}
    assert make_human("forgetful").label == "forgetful(forget_after=20)"
    assert set(human_names()) >= {"greedy", "boltzmann", "epsilon", "mismatch", "forgetful", "slow"}


def test_a_population_draws_traits_within_bounds_by_seed() -> None:
    pop = parse_population("epsilon", ["epsilon=0.2:0.3"])
    draws = [pop.draw(make_rng(s, "participant")) for s in range(200)]
    values = [d.params_dict["epsilon"] for d in draws]
    assert all(0.0 <= v <= 1.0 for v in values) and len(set(values)) > 100
    assert pop.draw(make_rng(5, "participant")) == draws[5]
    slow = Population("slow", parse_population("slow", ["k=2.4:1"]).traits).draw(make_rng(1, "participant"))
    assert isinstance(slow.params_dict["k"], int)
    assert parse_population("greedy", []).draw(make_rng(0)) == make_human("greedy")


@pytest.mark.parametrize(
    ("specs", "message"),
    [
        (["tau=0.5:0.1"], "human 'epsilon' has no parameter 'tau'"),
        (["epsilon"], "population trait must be TRAIT=MEAN:SD, got 'epsilon'"),
        (["epsilon=0.1:-1"], "sd of epsilon must be >= 0"),
        (["epsilon=2:0.1"], "mean of epsilon must be in [0, 1], got 2.0"),
    ],
)
def test_bad_populations_are_refused(specs: list[str], message: str) -> None:
    with pytest.raises(ValueError) as info:
        parse_population("epsilon", specs)
    assert message in str(info.value)
