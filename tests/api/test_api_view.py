"""The view over real HTTP: assigned per trial at entry, told to the game page, exported.

`first_person.toml` (shipped) makes the view a within factor; a between-subject study is
written here. The view is trial data the participant needs to draw the game, never hidden state.
"""

from __future__ import annotations

import csv
import io
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.utils.db import fresh_database
from tests.utils.participants import assert_blind, bearer, enter
from tests.utils.server import LiveServer, live_server

BETWEEN = """
slug = "between_view"
title = "between"
consent = "c"
instructions = "i"
remember_seen = true
[practice]
layout = "practice"
[factors]
planner = ["greedy"]
layout = ["island_1", "u_shaped_1"]
[between]
view = ["top_down", "first_person"]
[questionnaire]
preset = "none"
[completion]
code = "BETWEEN1"
"""


def test_within_view_study_assigns_both_views_and_tells_the_page(live: LiveServer) -> None:
    with live.client() as http:
        entry = enter(http, "first_person", participant="fp1")
        trials = entry["trials"]
        assert trials[0]["practice"] and trials[0]["view"] == "first_person"  # practice.view
        assert sorted(t["view"] for t in trials[1:]) == ["first_person", "top_down"]
        auth = bearer(entry["token"])
        for trial in trials:
            detail = http.get(f"/api/trials/{trial['trial_id']}", headers=auth)
            assert detail.status_code == 200
            assert_blind(detail)
            body = detail.json()
            assert body["view"] == trial["view"]
            assert body["remember_seen"] is False
            assert body["fov_degrees"] == 120
        progress = http.get(f"/api/participants/{entry['participant_id']}", headers=auth).json()
        assert [t["view"] for t in progress["trials"]] == [t["view"] for t in trials]
        # The second participant gets the other order: the view is counterbalanced.
        second = enter(http, "first_person", participant="fp2")["trials"]
        assert [t["view"] for t in second[1:]] == [t["view"] for t in reversed(trials[1:])]

        admin = http.get("/api/admin/studies/first_person/participants", headers=live.admin_headers)
        assert admin.status_code == 200
        by_id = {t["trial_id"]: t["view"] for p in admin.json() for t in p["trials"]}
        assert all(by_id[t["trial_id"]] == t["view"] for t in trials)


@pytest.fixture
def between_server(tmp_path: Path) -> Iterator[LiveServer]:
    studies = tmp_path / "studies"
    studies.mkdir()
    (studies / "between_view.toml").write_text(BETWEEN, encoding="utf-8")
    with fresh_database("sqlite", tmp_path) as url, live_server(url, studies_dir=studies) as server:
        yield server


def test_between_view_gives_each_participant_one_view_alternating(between_server: LiveServer) -> None:
    with between_server.client() as http:
        views = []
        for n in range(4):
            entry = enter(http, "between_view", participant=f"b{n}")
            assigned = {t["view"] for t in entry["trials"]}
            assert len(assigned) == 1, entry["trials"]  # practice included
            views.append(assigned.pop())
            detail = http.get(f"/api/trials/{entry['trials'][0]['trial_id']}", headers=bearer(entry["token"]))
            assert detail.json()["remember_seen"] is True
        assert Counter(views) == {"top_down": 2, "first_person": 2}
        assert views[0] != views[1]

        export = http.get("/api/admin/studies/between_view/export/trials.csv", headers=between_server.admin_headers)
        assert export.status_code == 200
        rows = list(csv.DictReader(io.StringIO(export.text)))
        assert len(rows) == 4 * 3
        per_participant = {}
        for row in rows:
            per_participant.setdefault(row["participant_id"], set()).add(row["view"])
        assert sorted(v for s in per_participant.values() for v in s) == sorted(views)
