"""Control characters in every text a client sends, on SQLite and PostgreSQL (issue 25, item 1).

A NUL was a 500 on PostgreSQL (it stores no NUL in text or JSONB) and the server's next query
on that pooled connection failed too. Now every string field refuses control characters with a
422 naming the field, except a participant's free-text answer, which is stored with the
reversible escape of schemas/text.py. After each refused request the server still answers a
request that reads the database.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from steakhouse.server.schemas.text import escape_free_text, unescape_free_text

from tests.utils.db import fresh_database
from tests.utils.participants import bearer, enter, finish_trial_in_db
from tests.utils.server import LiveServer, live_server
from tests.utils.studies import studies_dir

CONTROLS = [chr(c) for c in (*range(0x20), 0x7F)]
BREAKS = {"\t", "\n", "\r"}

STUDY = """
slug = "ctl"
title = "Control characters"
horizon = 100000
consent = "ok?"
instructions = "play"

[factors]
planner = ["greedy"]
layout = ["island_1"]

[questionnaire]
preset = "none"

[[questionnaire.items]]
id = "comment"
prompt = "Anything?"
kind = "text"
required = false
max_length = 2000

[completion]
code = "CTL-OK"
"""


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def server(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    root = tmp_path_factory.mktemp("ctl")
    pg = request.getfixturevalue("pg_url") if request.param == "postgres" else None
    folder = studies_dir(root, ctl=STUDY)
    with fresh_database(request.param, root, pg) as url, live_server(url, studies_dir=folder) as live:
        yield live


def _still_serves(http: httpx.Client, live: LiveServer) -> None:
    """A request that queries the database, on the same client connection."""
    response = http.get("/api/admin/studies", headers=live.admin_headers)
    assert response.status_code == 200, response.text


def _refused(response: httpx.Response, loc_start: list[str | int]) -> None:
    assert response.status_code == 422, response.text
    locs = [p["loc"] for p in response.json()["detail"]]
    assert any(loc[: len(loc_start)] == loc_start for loc in locs), locs


def _entry_bodies(char: str) -> list[tuple[dict[str, Any], list[str | int]]]:
    return [
        ({"external_ids": {"PROLIFIC_PID": f"a{char}b"}}, ["body", "external_ids", "PROLIFIC_PID"]),
        ({"external_ids": {"PROLIFIC_PID": "ok1", "STUDY_ID": f"{char}"}}, ["body", "external_ids"]),
        ({"external_ids": {"PROLIFIC_PID": "ok2", f"K{char}": "x"}}, ["body", "external_ids"]),
    ]


@pytest.mark.parametrize("route", ["participants", "checks"])
def test_recruitment_ids_refuse_every_control_character(server: LiveServer, route: str) -> None:
    check = {"window_width": 1600, "window_height": 900, "rtt_ms": [10.0], "webgl": True}
    with server.client() as http:
        for char in CONTROLS:
            for body, loc in _entry_bodies(char):
                payload = {**body, **check} if route == "checks" else body
                _refused(http.post(f"/api/studies/ctl/{route}", json=payload), loc)
        _still_serves(http, server)


def test_exclusion_reason_refuses_controls_but_keeps_line_breaks(server: LiveServer) -> None:
    with server.client() as http:
        pid = enter(http, "ctl", PROLIFIC_PID="excl")["participant_id"]
        url = f"/api/admin/participants/{pid}/exclude"
        for char in CONTROLS:
            response = http.post(url, headers=server.admin_headers, json={"reason": f"left{char}early"})
            if char in BREAKS:
                assert response.status_code == 200, response.text
                assert response.json()["exclusion_reason"] == f"left{char}early"
            else:
                _refused(response, ["body", "reason"])
            _still_serves(http, server)


def test_study_upload_refuses_controls_in_toml_text_escapes_and_json(server: LiveServer) -> None:
    url, admin = "/api/admin/studies/ctl2", server.admin_headers
    base = json.loads(json.dumps({"slug": "ctl2", "title": "t", "consent": "c", "instructions": "i"}))
    base |= {"factors": {"planner": ["greedy"], "layout": ["island_1"]}, "completion": {"code": "CTL2-OK"}}
    with server.client() as http:
        for char in CONTROLS:
            if char not in BREAKS:
                raw = STUDY.replace('"Control characters"', f'"a{char}b"').replace('"ctl"', '"ctl2"')
                _refused(http.put(url, headers=admin, json={"toml": raw}), ["body", "toml"])
            # TOML's own \\uXXXX escape: the text is clean, the parsed config is not.
            escaped = STUDY.replace('"Control characters"', f'"a\\u{ord(char):04X}b"').replace('"ctl"', '"ctl2"')
            response = http.put(url, headers=admin, json={"toml": escaped})
            if char in BREAKS:
                assert response.status_code in (200, 201), response.text
            else:
                _refused(response, ["body"])
                assert "control characters" in response.text
            if char not in BREAKS:
                bad_value = {"config": base | {"title": f"x{char}"}}
                _refused(http.put(url, headers=admin, json=bad_value), ["body", "config"])
            _refused(http.put(url, headers=admin, json={"config": base | {f"k{char}": 1}}), ["body", "config"])
            _still_serves(http, server)


def test_urls_with_control_characters_are_refused(server: LiveServer) -> None:
    # A query value with one is refused (422 naming the query); a path with one names nothing
    # there can be: 404 (NUL before any route, the others from the route's own lookup).
    with server.client() as http:
        for char in CONTROLS:
            quoted = f"%{ord(char):02X}"
            assert http.get(f"/api/admin/studies/a{quoted}b", headers=server.admin_headers).status_code == 404
            assert http.get(f"/api/studies/a{quoted}b").status_code == 404
            _refused(http.get(f"/study/ctl?PROLIFIC_PID=a{quoted}b"), ["query"])
            _still_serves(http, server)


def test_a_free_text_answer_is_never_refused_and_comes_back_unescaped(server: LiveServer) -> None:
    text = "".join(CONTROLS) + " literal pictures \u2400\u2426\u2421 and text"
    with server.client() as http:
        entry = enter(http, "ctl", PROLIFIC_PID="free")
        pid, auth, tid = entry["participant_id"], bearer(entry["token"]), entry["trials"][0]["trial_id"]
        assert http.post(f"/api/participants/{pid}/consent", headers=auth).status_code == 200
        finish_trial_in_db(server.database_url, tid)
        bad_key = http.post(f"/api/trials/{tid}/questionnaire", headers=auth, json={"answers": {"c\x00": "x"}})
        _refused(bad_key, ["body", "answers"])
        response = http.post(f"/api/trials/{tid}/questionnaire", headers=auth, json={"answers": {"comment": text}})
        assert response.status_code == 201, response.text
        stored = response.json()["answers"]["comment"]
        assert "\x00" not in stored
        assert unescape_free_text(stored) == text
        assert response.json()["next"]["step"] == "complete"
        admin = http.get(f"/api/admin/participants/{pid}", headers=server.admin_headers).json()
        assert admin["trials"][0]["questionnaire"]["comment"] == stored
        # The same answer again is the same answer (200), on both databases.
        again = http.post(f"/api/trials/{tid}/questionnaire", headers=auth, json={"answers": {"comment": text}})
        assert again.status_code == 200, again.text


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(alphabet=st.characters(codec="utf-8") | st.sampled_from([*CONTROLS, "\u2400", "\u2426", "\u243f"])))
def test_free_text_escape_is_reversible_and_leaves_no_control(text: str) -> None:
    stored = escape_free_text(text)
    assert unescape_free_text(stored) == text
    assert not any(c in stored for c in CONTROLS if c not in BREAKS)
    if not any(c in text for c in CONTROLS) and not any(0x2400 <= ord(c) <= 0x243F for c in text):
        assert stored == text


@settings(max_examples=25, deadline=None)
@given(
    field=st.sampled_from(["PROLIFIC_PID", "STUDY_ID", "SESSION_ID", "participant"]),
    prefix=st.text(max_size=5),
    char=st.sampled_from(CONTROLS),
    suffix=st.text(max_size=5),
)
def test_any_id_with_a_control_character_is_a_422_never_a_500(
    server: LiveServer, field: str, prefix: str, char: str, suffix: str
) -> None:
    ids = {field: prefix + char + suffix}
    if field not in ("PROLIFIC_PID", "participant"):
        ids["PROLIFIC_PID"] = "hyp"
    with server.client() as http:
        response = http.post("/api/studies/ctl/participants", json={"external_ids": ids})
        assert response.status_code == 422, response.text
        _still_serves(http, server)


@pytest.mark.parametrize("char", ["%00", "%01", "%1F", "%7F"])
def test_a_control_character_in_a_path_finds_nothing_never_a_500(server: LiveServer, char: str) -> None:
    # NUL is refused before any route (no database text can hold it); the others reach the route,
    # which finds no such study: a 404 either way, on both databases, and the server goes on.
    with server.client() as http:
        response = http.get(f"/api/studies/a{char}b")
        assert response.status_code == 404, response.text
        assert isinstance(response.json()["detail"], str)
        _still_serves(http, server)
