"""Tokens: a participant's token reaches only their own data; admin routes need the admin token."""

from __future__ import annotations

import re

import httpx
import pytest

from tests.utils.db import fresh_database
from tests.utils.participants import bearer, enter, finish_trial_in_db
from tests.utils.server import LiveServer, live_server

ADMIN_GETS = (
    "/api/admin/studies",
    "/api/admin/studies/paper_2x2",
    "/api/admin/studies/paper_2x2/participants",
    "/api/admin/studies/paper_2x2/counterbalance",
)


def test_another_participants_token_gets_nothing(live: LiveServer) -> None:
    with live.client() as http:
        alice = enter(http, "paper_2x2", participant="alice")
        bob = enter(http, "paper_2x2", participant="bob")
        a_id, b_auth = alice["participant_id"], bearer(bob["token"])
        a_trial = alice["trials"][1]["trial_id"]
        finish_trial_in_db(live.database_url, a_trial)

        for response in (
            http.get(f"/api/participants/{a_id}", headers=b_auth),
            http.post(f"/api/participants/{a_id}/consent", headers=b_auth),
            http.get(f"/api/trials/{a_trial}", headers=b_auth),
            http.post(f"/api/trials/{a_trial}/questionnaire", headers=b_auth, json={"answers": {}}),
        ):
            assert response.status_code in (403, 404), response.text
            assert "alice" not in response.text and a_trial not in response.text

        # Bob's failed consent for Alice did not consent Alice.
        a_view = http.get(f"/api/participants/{a_id}", headers=bearer(alice["token"]))
        assert a_view.json()["consented"] is False


@pytest.mark.parametrize(
    "headers",
    [{}, {"Authorization": "Bearer not-a-token"}, {"Authorization": "Basic abc"}],
    ids=["none", "unknown", "wrong-scheme"],
)
def test_participant_calls_without_a_valid_token_are_401(live: LiveServer, headers: dict[str, str]) -> None:
    with live.client() as http:
        entry = enter(http, "paper_2x2", participant="carol")
        response = http.get(f"/api/participants/{entry['participant_id']}", headers=headers)
        assert response.status_code == 401


def test_admin_routes_need_the_admin_token(live: LiveServer) -> None:
    with live.client() as http:
        entry = enter(http, "paper_2x2", participant="dave")
        participant_token = bearer(entry["token"])
        trial = entry["trials"][0]["trial_id"]
        paths = (*ADMIN_GETS, f"/api/admin/trials/{trial}", f"/api/admin/trials/{trial}/events")
        for path in paths:
            assert http.get(path).status_code == 401, path
            assert http.get(path, headers=bearer("wrong")).status_code == 401, path
            assert http.get(path, headers=participant_token).status_code == 401, path
            assert http.get(path, headers=live.admin_headers).status_code == 200, path
        exclude = f"/api/admin/participants/{entry['participant_id']}/exclude"
        assert http.post(exclude, json={"reason": "x"}).status_code == 401
        assert http.put("/api/admin/studies/paper_2x2", json={"toml": ""}).status_code == 401


def test_generated_admin_token_is_printed_once_and_kept(tmp_path) -> None:
    with fresh_database("sqlite", tmp_path) as url:
        with live_server(url, admin_token="") as first:
            match = re.search(r"keep it:\s+(\S+)", first.log_text())
            assert match, first.log_text()
            token = match.group(1)
            with first.client() as http:
                assert http.get("/api/admin/studies", headers=bearer(token)).status_code == 200
        with live_server(url, admin_token="") as second:
            assert "keep it" not in second.log_text()
            assert token not in second.log_text()
            response = httpx.get(f"{second.base_url}/api/admin/studies", headers=bearer(token))
            assert response.status_code == 200
