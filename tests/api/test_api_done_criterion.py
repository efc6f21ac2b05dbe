"""Issue 4's done criterion, through a running uvicorn with an httpx client, on both databases:
40 participants enter paper_2x2 (most in parallel), each gets a valid order, the fill stays
balanced within one, and resume, blinding and auth hold."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import httpx
from steakhouse.study.config import load_study
from steakhouse.study.counterbalance import condition_orders

from tests.utils.participants import assert_blind, bearer
from tests.utils.server import REPO, LiveServer

PAPER = load_study(REPO / "studies" / "paper_2x2.toml")
ORDERS = [[(c.planner, c.layout) for c in order] for order in condition_orders(PAPER)]
N = 40
SEQUENTIAL = 8


def enter(http: httpx.Client, pid: str) -> dict[str, Any]:
    response = http.post(
        "/api/studies/paper_2x2/participants",
        json={"external_ids": {"PROLIFIC_PID": pid, "STUDY_ID": "paper", "SESSION_ID": f"s-{pid}"}},
    )
    assert response.status_code == 201, response.text
    assert_blind(response)
    return response.json()


def fill(http: httpx.Client, live: LiveServer) -> list[int]:
    body = http.get("/api/admin/studies/paper_2x2/counterbalance", headers=live.admin_headers)
    return [o["counted"] for o in body.json()["orders"]]


def test_forty_participants_balanced_resumable_blind_and_private(live: LiveServer) -> None:
    with live.client() as http:
        entries: dict[str, dict[str, Any]] = {}
        for i in range(SEQUENTIAL):
            entries[f"P{i:02d}"] = enter(http, f"P{i:02d}")
            counts = fill(http, live)
            assert max(counts) - min(counts) <= 1, counts
        with ThreadPoolExecutor(max_workers=16) as pool:
            rest = [f"P{i:02d}" for i in range(SEQUENTIAL, N)]
            for pid, entry in zip(rest, pool.map(lambda p: enter(http, p), rest), strict=True):
                entries[pid] = entry
        assert len({e["participant_id"] for e in entries.values()}) == N

        # Balanced: 40 over 4 orders is exactly 10 each.
        counts = fill(http, live)
        assert counts == [N // len(ORDERS)] * len(ORDERS), counts

        # Each participant's trials are the practice, then their order's four conditions.
        admin_rows = http.get("/api/admin/studies/paper_2x2/participants", headers=live.admin_headers).json()
        assert len(admin_rows) == N
        by_id = {row["participant_id"]: row for row in admin_rows}
        for entry in entries.values():
            row = by_id[entry["participant_id"]]
            trials = row["trials"]
            assert trials[0]["practice"] and trials[0]["layout"] == "practice"
            cells = [(t["planner"], t["layout"]) for t in trials[1:]]
            assert cells == ORDERS[row["order_index"]]
            assert [t["trial_id"] for t in trials] == [t["trial_id"] for t in entry["trials"]]
            assert [t["layout"] for t in entry["trials"][1:]] == [lay for _, lay in cells]
            assert len({t["seed"] for t in trials}) == len(trials)

        # Resume, in parallel too: same participant, same trials, no new slot taken.
        again = list(entries)[::4]
        with ThreadPoolExecutor(max_workers=8) as pool:
            resumed = list(pool.map(lambda p: enter(http, p), again))
        for pid, entry in zip(again, resumed, strict=True):
            assert entry["resumed"] is True
            assert entry["participant_id"] == entries[pid]["participant_id"]
            assert entry["trials"] == entries[pid]["trials"]
        assert fill(http, live) == counts

        # Blinding and auth on every participant's own calls; others' data stays closed.
        ids = list(entries.values())
        for i, entry in enumerate(ids):
            auth = bearer(entry["token"])
            own = http.get(f"/api/participants/{entry['participant_id']}", headers=auth)
            assert own.status_code == 200
            assert_blind(own)
            trial = http.get(f"/api/trials/{entry['trials'][1]['trial_id']}", headers=auth)
            assert trial.status_code == 200
            assert_blind(trial)
            other = ids[(i + 1) % N]
            assert http.get(f"/api/participants/{other['participant_id']}", headers=auth).status_code == 403
            assert http.get(f"/api/trials/{other['trials'][1]['trial_id']}", headers=auth).status_code == 404
        assert http.get("/api/admin/studies/paper_2x2/participants").status_code == 401
