"""An empty optional answer is an answer (issue 25, item 2).

A questionnaire whose items were all optional and all left blank was stored as nothing: 201,
but `next` stayed `questionnaire`, so a participant who typed nothing (the page sends null for
an empty box) and the bots were stuck on it. Checked for all-optional, all-required and mixed
questionnaires, with blank answers as the page sends them and with the bots' own answers.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from steakhouse.bots.participant import questionnaire_answers
from steakhouse.domain.seeding import make_rng

from tests.utils.participants import bearer, enter, finish_trial_in_db
from tests.utils.server import LiveServer, live_server
from tests.utils.studies import studies_dir

ITEMS = {
    "allopt": [("comment", "text", False), ("mood", "scale", False)],
    "allreq": [("comment", "text", True), ("mood", "scale", True)],
    "mixed": [("comment", "text", False), ("mood", "scale", True), ("notes", "text", True)],
}


def _study(slug: str, items: list[tuple[str, str, bool]]) -> str:
    blocks = "".join(
        f'\n[[questionnaire.items]]\nid = "{id_}"\nprompt = "{id_}?"\nkind = "{kind}"\nrequired = {str(req).lower()}\n'
        for id_, kind, req in items
    )
    return f"""
slug = "{slug}"
title = "{slug}"
horizon = 100000
consent = "ok?"
instructions = "play"
[factors]
planner = ["greedy"]
layout = ["island_1", "u_shaped_3"]
[questionnaire]
preset = "none"
{blocks}
[completion]
code = "{slug.upper()}-OK"
"""


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    root = tmp_path_factory.mktemp("blanks")
    folder = studies_dir(root, **{slug: _study(slug, items) for slug, items in ITEMS.items()})
    with live_server(f"sqlite:///{Path(root) / 'db.sqlite'}", studies_dir=folder) as s:
        yield s


def _at_questionnaire(
    http: httpx.Client, live: LiveServer, slug: str, pid_name: str
) -> tuple[str, dict[str, str], list[str]]:
    entry = enter(http, slug, PROLIFIC_PID=pid_name)
    pid, auth = entry["participant_id"], bearer(entry["token"])
    assert http.post(f"/api/participants/{pid}/consent", headers=auth).status_code == 200
    trial_ids = [t["trial_id"] for t in entry["trials"]]
    finish_trial_in_db(live.database_url, trial_ids[0])
    assert http.get(f"/api/participants/{pid}", headers=auth).json()["next"] == {
        "step": "questionnaire",
        "trial_id": trial_ids[0],
    }
    return pid, auth, trial_ids


def _blank(slug: str) -> dict[str, Any]:
    return {id_: None for id_, _, _ in ITEMS[slug]}


def test_all_optional_left_blank_moves_on(server: LiveServer) -> None:
    with server.client() as http:
        for n, answers in enumerate([_blank("allopt"), {}]):
            _, auth, trials = _at_questionnaire(http, server, "allopt", f"blank{n}")
            posted = http.post(f"/api/trials/{trials[0]}/questionnaire", headers=auth, json={"answers": answers})
            assert posted.status_code == 201, posted.text
            assert posted.json()["next"] == {"step": "trial", "trial_id": trials[1]}
            assert http.get(f"/api/trials/{trials[0]}", headers=auth).json()["questionnaire"] == "done"
            again = http.post(f"/api/trials/{trials[0]}/questionnaire", headers=auth, json={"answers": answers})
            assert again.status_code == 200, again.text
            other = http.post(f"/api/trials/{trials[0]}/questionnaire", headers=auth, json={"answers": {"mood": 3}})
            assert other.status_code == 409, other.text
        # The export has a row per item, the skipped ones with neither value.
        csv = http.get("/api/admin/studies/allopt/export/questionnaires.csv", headers=server.admin_headers)
        assert csv.status_code == 200, csv.text
        assert csv.text.count("\n") >= 1 + 2 * len(ITEMS["allopt"])


def test_all_required_left_blank_is_refused_per_item(server: LiveServer) -> None:
    with server.client() as http:
        _, auth, trials = _at_questionnaire(http, server, "allreq", "req")
        posted = http.post(f"/api/trials/{trials[0]}/questionnaire", headers=auth, json={"answers": _blank("allreq")})
        assert posted.status_code == 422, posted.text
        assert sorted(p["loc"][-1] for p in posted.json()["detail"]) == ["comment", "mood"]
        full = {"comment": "fine", "mood": 4}
        posted = http.post(f"/api/trials/{trials[0]}/questionnaire", headers=auth, json={"answers": full})
        assert posted.status_code == 201, posted.text
        assert posted.json()["next"] == {"step": "trial", "trial_id": trials[1]}


def test_mixed_with_the_optional_blank_moves_on(server: LiveServer) -> None:
    with server.client() as http:
        _, auth, trials = _at_questionnaire(http, server, "mixed", "mix")
        answers = {"comment": None, "mood": 2, "notes": "ok"}
        posted = http.post(f"/api/trials/{trials[0]}/questionnaire", headers=auth, json={"answers": answers})
        assert posted.status_code == 201, posted.text
        assert posted.json()["answers"] == {"mood": 2, "notes": "ok"}
        assert posted.json()["next"] == {"step": "trial", "trial_id": trials[1]}


@pytest.mark.parametrize("slug", sorted(ITEMS))
def test_the_bots_answers_move_them_on(server: LiveServer, slug: str) -> None:
    with server.client() as http:
        _, auth, trials = _at_questionnaire(http, server, slug, f"bot-{slug}")
        items = http.get(f"/api/trials/{trials[0]}", headers=auth).json()["questionnaire_items"]
        answers = questionnaire_answers(items, make_rng(0, "participant", 0))
        posted = http.post(f"/api/trials/{trials[0]}/questionnaire", headers=auth, json={"answers": answers})
        assert posted.status_code == 201, posted.text
        assert posted.json()["next"] == {"step": "trial", "trial_id": trials[1]}
