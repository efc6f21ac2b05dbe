"""The planners decide exactly as the recorded reference does (fixtures/planner_decisions.json,
made by tests/agents/decision_record.py): the same robot action at every tick, the same states
(episode digest) and the same diagnostics (belief, Q per action, plan) for whole episodes. Speed
work must keep this; a deliberate change of the planner's semantics regenerates the fixture."""

from __future__ import annotations

import json

from tests.agents.decision_record import FIXTURE, record


def test_episodes_decide_as_the_recorded_reference() -> None:
    expected = json.loads(FIXTURE.read_text())
    got = record()
    assert [(e["layout"], e["planner"], e["seed"]) for e in got] == [
        (e["layout"], e["planner"], e["seed"]) for e in expected
    ]
    for g, e in zip(got, expected, strict=True):
        where = f"{e['layout']} {e['planner']} seed {e['seed']}"
        assert g["robot_actions"] == e["robot_actions"], f"{where}: robot actions differ"
        assert g["digest"] == e["digest"], f"{where}: states differ"
        assert g["decisions_sha256"] == e["decisions_sha256"], f"{where}: decision diagnostics differ"
        assert g["timesteps"] == e["timesteps"]
