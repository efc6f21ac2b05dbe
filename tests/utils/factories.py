"""A study written straight through the store functions the server uses, for export tests.

Events are synthetic but shaped like the game loop's rows (same keys, same types), and each
finished trial's metrics are computed by the game loop's own `trial_metrics`, as the server
does. Text fields carry what a hostile or careless recruitment URL or participant could send.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any

from steakhouse.server.game.metrics import trial_metrics
from steakhouse.store import participants as participant_store
from steakhouse.store import questionnaires as answer_store
from steakhouse.store import studies as study_store
from steakhouse.store import trials as trial_store
from steakhouse.store.db import Database
from steakhouse.study.config import parse_study_text

SLUG = "exptest"
STUDY_TOML = f"""
slug = "{SLUG}"
title = "export test"
consent = "ok"
instructions = "ok"
horizon = 400

[practice]
layout = "practice"

[factors]
planner = ["greedy", "fov_aware"]
layout = ["island_1", "u_shaped_1"]

[questionnaire]
preset = "nasa_tlx"

[[questionnaire.items]]
id = "comments"
prompt = "Anything else?"
kind = "text"
required = false

[completion]
code = "EXPTEST-OK"
"""
CONDITIONS = [(p, lay) for p in ("greedy", "fov_aware") for lay in ("island_1", "u_shaped_1")]
TLX = ("tlx_mental", "tlx_physical", "tlx_temporal", "tlx_performance", "tlx_effort", "tlx_frustration")
# Every start a spreadsheet runs as a formula, plus one that must stay as it is.
HOSTILE = ['=HYPERLINK("http://x","y")', "+1+1", "-2+3", "@SUM(A1)", "\t=1", "\r=1"]
UNICODE_TEXT = 'Größe, "quoted"\nnew line – ✓'


def payload(tick: int, rng: random.Random, *, last: bool, orders_left: int) -> dict[str, Any]:
    miss = rng.random() < 0.1
    interrupt = rng.random() < 0.15
    subtask = None if interrupt else rng.choice(["pickup_meat", "chop_onion", "deliver_dish"])
    fov = [[x, 3] for x in range(rng.randint(1, 6))]
    return {
        "tick": tick,
        "human_action": rng.choice(["up", "down", "left", "right", "stay", "interact"]),
        "robot_action": rng.choice(["up", "stay", "interact"]),
        "interrupt": interrupt,
        "human_subtask": subtask,
        "subtask_picked": subtask if rng.random() < 0.2 else None,
        "subtask_outcome": None if subtask is None else "active",
        "subtask_after": subtask,
        "kb_gap": rng.randint(0, 3),
        "kb": {"grill@8,3": "empty", "robot_holding": "nothing"},
        "robot_in_fov": rng.random() < 0.4,
        "fov": fov,
        "planner_ms": None if miss else round(rng.uniform(1, 80), 3),
        "planner_compute_ms": None if miss else round(rng.uniform(1, 60), 3),
        "deadline_miss": miss,
        "fallback": "stay" if miss else None,
        "planner_error": None,
        "robot_info": {"belief": {"pickup_meat": 0.5}},
        "lateness_ms": round(rng.uniform(0, 5), 3),
        "elapsed_s": round(tick * 0.25, 3),
        "events": [],
        "delivered": 2 - orders_left if last else 0,
        "orders_left": orders_left if last else 2,
        "done": last,
        "end_reason": ("completed" if orders_left == 0 else "horizon") if last else None,
        "state": {
            "tick": tick + 1,
            "agents": [
                {"pos": [2, 2], "facing": [0, -1], "holding": "meat"},
                {"pos": [4, 1], "facing": [1, 0], "holding": None},
            ],
            "grills": [None],
            "boards": [None],
            "sinks": [None],
            "counters": [],
            "delivered": 0,
            "orders": 2,
        },
        "digest": f"{tick:064x}",
        **({"pauses": [{"seconds": 1.5, "reason": "disconnect"}]} if tick == 3 else {}),
        **({"future_field": {"x": -1}} if tick == 0 else {}),
    }


@dataclass
class SeededStudy:
    study_id: int
    participants: list[str] = field(default_factory=list)
    trials: dict[str, list[dict[str, Any]]] = field(default_factory=dict)  # trial id -> payloads
    n_events: int = 0


def seed_study(
    database_url: str,
    *,
    n_participants: int = 4,
    ticks: int = 30,
    seed: int = 1,
    unfinished_last: bool = True,
) -> SeededStudy:
    """Participants 0..n-1, each with a practice trial and the four conditions.

    Participant 0 enrolled with hostile recruitment ids and wrote hostile/Unicode text; the
    last one (when `unfinished_last`) has not finished its last trial; participant 1 is excluded.
    """
    rng = random.Random(seed)
    config = parse_study_text(STUDY_TOML, source="exptest.toml")
    db = Database(database_url)
    try:
        with db.session() as session:
            study = study_store.create_study(session, slug=SLUG)
            version = study_store.add_version(
                session,
                study=study,
                config=config.model_dump(mode="json"),
                config_hash=config.config_hash(),
                origin="test",
                source_text=STUDY_TOML,
                warnings=[],
            )
            seeded = SeededStudy(study_id=study.id)
            for i in range(n_participants):
                pid = f"p_{i:04d}{seed:04d}"
                ids = {"PROLIFIC_PID": f"pid-{i}", "SESSION_ID": f"s-{i}"}
                if i == 0:
                    ids = {"PROLIFIC_PID": HOSTILE[0], "STUDY_ID": HOSTILE[1], "SESSION_ID": HOSTILE[2]}
                participant_store.create_participant(
                    session,
                    participant_id=pid,
                    study_id=study.id,
                    study_version_id=version.id,
                    external_key=f"PROLIFIC_PID:{ids['PROLIFIC_PID']}",
                    external_ids=ids,
                    order_index=i % 4,
                    order_key="|".join(f"{p}/{lay}" for p, lay in CONDITIONS),
                )
                seeded.participants.append(pid)
                plan = [("greedy", "practice", True), *((p, lay, False) for p, lay in CONDITIONS)]
                for position, (planner, layout, practice) in enumerate(plan):
                    tid = f"t_{i:04d}{position:02d}{seed:04d}"
                    trial_store.create_trial(
                        session,
                        trial_id=tid,
                        participant_id=pid,
                        position=position,
                        practice=practice,
                        planner=planner,
                        planner_params={},
                        layout=layout,
                        seed=rng.randrange(2**62),
                    )
                    if unfinished_last and i == n_participants - 1 and position == len(plan) - 1:
                        continue  # still pending: no events, no metrics
                    trial_store.update_trial_progress(session, trial_id=tid, status="running")
                    orders_left = rng.choice([0, 0, 1])
                    rows = [payload(t, rng, last=t == ticks - 1, orders_left=orders_left) for t in range(ticks)]
                    trial_store.append_events(
                        session, trial_id=tid, rows=[{"tick": r["tick"], "payload": r} for r in rows]
                    )
                    trial_store.finish_trial(session, trial_id=tid, status="done", metrics=trial_metrics(rows))
                    seeded.trials[tid] = rows
                    seeded.n_events += len(rows)
                    if not practice:
                        answers: dict[str, int | str] = {k: 5 * rng.randint(0, 20) for k in TLX}
                        if i == 0:
                            answers["comments"] = HOSTILE[3] if position == 1 else UNICODE_TEXT
                        answer_store.save_answers(session, participant_id=pid, trial_id=tid, answers=answers)
                session.flush()
            if n_participants > 1:
                excluded = participant_store.get_participant(session, participant_id=seeded.participants[1])
                assert excluded is not None
                participant_store.exclude(session, participant=excluded, reason=HOSTILE[4])
            session.commit()
        return seeded
    finally:
        db.dispose()


def add_events(database_url: str, trial_id: str, start: int, count: int, *, seed: int = 2) -> None:
    """Append `count` more synthetic ticks to a trial (for the bounded-memory test)."""
    rng = random.Random(seed)
    db = Database(database_url)
    try:
        with db.session() as session:
            for begin in range(start, start + count, 5000):
                rows = [
                    {"tick": t, "payload": payload(t, rng, last=False, orders_left=2)}
                    for t in range(begin, min(begin + 5000, start + count))
                ]
                trial_store.append_events(session, trial_id=trial_id, rows=rows)
                session.commit()
    finally:
        db.dispose()
