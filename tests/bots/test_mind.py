"""The model participant knows only what its frames show.

Played headless against the server's trial state machine (every frame delivered), its KB after
each frame must equal the KB the perception code built on the server from the true world (the
`kb` of the stored row), every KB change must be explained by the frame it came from, and its
choices must be a function of the frames and its seed alone.
"""

from __future__ import annotations

from typing import Any

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.bots.headless import play_trial
from steakhouse.bots.mind import Choice, ModelMind, noise_levels
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng


def _visible_keys(k: Any, frame: dict[str, Any]) -> set[str]:
    shown = {tuple(t["pos"]) for t in frame["visible"]}
    keys = {v.key for v in k.knowledge.vars if v.pos is not None and v.pos in shown}
    if frame["robot"] is not None:
        keys.add("robot_holding")
    return keys


@pytest.mark.parametrize(
    ("layout", "planner", "seed", "noise"),
    [("island_1", "greedy", 1, 0.0), ("u_shaped_3", "greedy", 2, 0.3), ("u_shaped_3", "fov_aware", 3, 0.1)],
)
def test_kb_from_frames_equals_the_servers_kb_and_uses_only_what_was_seen(
    layout: str, planner: str, seed: int, noise: float
) -> None:
    k = kitchen(resolve_layout(layout))
    mind = ModelMind(k, make_rng(seed, "participant", 1), noise)
    kbs: dict[int, dict[str, str]] = {}
    previous: dict[str, str] = mind.knowledge.kb.to_dict(k.knowledge.vars)

    def check(frame: dict[str, Any], m: ModelMind) -> None:
        nonlocal previous
        now = m.knowledge.kb.to_dict(k.knowledge.vars)
        kbs[frame["tick"]] = now
        changed = {key for key in now if now[key] != previous[key]}
        assert changed <= _visible_keys(k, frame), (frame["tick"], changed)
        previous = now

    trial = play_trial(k, make_policy(planner, k), mind, seed=seed, max_ticks=250, keep_frames=True, on_frame=check)
    rows = trial.rows
    assert len(rows) > 50 and trial.choices
    for row in rows:
        assert kbs[row["tick"] + 1] == row["kb"], f"tick {row['tick'] + 1}"
    # The KB did change (the check above is not vacuous): stations were seen in use.
    assert any(kbs[t] != kbs[1] for t in kbs if t > 1)

    # The same frames and seed give the same choices: nothing else goes into them.
    again = ModelMind(k, make_rng(seed, "participant", 1), noise)
    replayed: list[tuple[int, Choice]] = []
    for frame in trial.frames:
        choice = again.on_frame(frame)
        if choice is not None and frame["tick"] < len(rows):
            replayed.append((frame["tick"], choice))
    assert replayed == trial.choices


def test_it_interrupts_when_its_subtask_becomes_pointless() -> None:
    # Over a few trials with a robot that fills stations too, a greedy model participant
    # finds stations taken and halts what it was doing.
    k = kitchen(resolve_layout("u_shaped_3"))
    interrupts = 0
    for seed in range(3):
        mind = ModelMind(k, make_rng(seed, "participant", 1), 0.0)
        trial = play_trial(k, make_policy("greedy", k), mind, seed=seed, max_ticks=300)
        sent = sum(1 for _, c in trial.choices if c.kind == "interrupt")
        # Each interrupt it sent was applied as a direct "stay" on the next tick.
        assert sum(1 for row in trial.rows if row["interrupt"]) == sent
        interrupts += sent
    assert interrupts > 0


def test_a_dropped_frame_counts_as_a_tick_of_not_looking() -> None:
    k = kitchen(resolve_layout("island_1"))
    mind = ModelMind(k, make_rng(0, "participant", 1))
    frames = play_trial(k, make_policy("greedy", k), mind, seed=0, max_ticks=60, keep_frames=True).frames
    full = ModelMind(k, make_rng(0, "participant", 1))
    gappy = ModelMind(k, make_rng(0, "participant", 1))
    for frame in frames:
        full.knowledge.observe(frame)
        if frame["tick"] != 30:
            gappy.knowledge.observe(frame)
        if frame["tick"] == 31:
            # Every streak restarted at tick 31: nothing has been watched for two ticks running.
            assert all(s <= 1 for s in gappy.knowledge.kb.streak)
    assert gappy.knowledge.tick == full.knowledge.tick


def test_noise_levels_spread_around_the_mean() -> None:
    levels = noise_levels(0.1)
    assert len(levels) == 6 and abs(sum(levels) / len(levels) - 0.1) < 1e-12
    assert levels[0] < levels[-1] <= 0.2
    assert noise_levels(0.0) == (0.0,) * 6
    with pytest.raises(ValueError):
        noise_levels(1.5)
