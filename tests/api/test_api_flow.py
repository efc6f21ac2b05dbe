"""The participant flow end to end over real HTTP: entry, consent, trials, questionnaires,
completion code; resume; blinding on every participant response."""

from __future__ import annotations

from steakhouse.study.config import load_study
from steakhouse.study.questionnaires import PRESETS

from tests.utils.participants import assert_blind, bearer, enter, finish_trial_in_db
from tests.utils.server import REPO, LiveServer

PAPER = load_study(REPO / "studies" / "paper_2x2.toml")


def full_answers() -> dict[str, int | str]:
    answers: dict[str, int | str] = {item.id: item.max for item in PRESETS["likert+nasa_tlx"]}
    answers["comments"] = "the robot waited for me"
    return answers


def test_participant_walks_the_whole_study(live: LiveServer) -> None:
    with live.client() as http:
        public = http.get("/api/studies/paper_2x2")
        assert public.status_code == 200
        assert_blind(public)
        assert public.json()["trials_total"] == 5

        entry_resp = http.post(
            "/api/studies/paper_2x2/participants",
            json={"external_ids": {"PROLIFIC_PID": "pp1", "STUDY_ID": "s1", "SESSION_ID": "x1"}},
        )
        assert entry_resp.status_code == 201
        assert_blind(entry_resp)
        entry = entry_resp.json()
        pid, auth = entry["participant_id"], bearer(entry["token"])
        assert entry["resumed"] is False
        trials = entry["trials"]
        assert [t["position"] for t in trials] == [0, 1, 2, 3, 4]
        assert [t["practice"] for t in trials] == [True, False, False, False, False]
        assert trials[0]["layout"] == "practice"
        assert sorted(t["layout"] for t in trials[1:]) == sorted(["u_shaped_3", "island_1"] * 2)

        progress = http.get(f"/api/participants/{pid}", headers=auth)
        assert progress.json()["next"] == {"step": "consent", "trial_id": None}
        consent = http.post(f"/api/participants/{pid}/consent", headers=auth)
        assert consent.status_code == 200
        assert_blind(consent)
        assert consent.json()["next"] == {"step": "trial", "trial_id": trials[0]["trial_id"]}

        # A questionnaire before its trial ended is refused.
        early = http.post(
            f"/api/trials/{trials[1]['trial_id']}/questionnaire",
            headers=auth,
            json={"answers": full_answers()},
        )
        assert early.status_code == 409

        for trial in trials:
            tid = trial["trial_id"]
            detail = http.get(f"/api/trials/{tid}", headers=auth)
            assert detail.status_code == 200
            assert_blind(detail)
            assert detail.json()["fov_degrees"] == 120
            finish_trial_in_db(live.database_url, tid)
            step = http.get(f"/api/participants/{pid}", headers=auth)
            assert_blind(step)
            if trial["practice"]:  # no questionnaire after the practice
                assert detail.json()["questionnaire_items"] == []
                assert step.json()["next"]["trial_id"] == trials[1]["trial_id"]
                continue
            assert step.json()["next"] == {"step": "questionnaire", "trial_id": tid}
            items = detail.json()["questionnaire_items"]
            assert len(items) == len(PAPER.questionnaire.all_items)
            posted = http.post(f"/api/trials/{tid}/questionnaire", headers=auth, json={"answers": full_answers()})
            assert posted.status_code == 201, posted.text
            assert_blind(posted)

        done = http.get(f"/api/participants/{pid}", headers=auth)
        assert_blind(done)
        body = done.json()
        assert body["next"]["step"] == "complete"
        assert body["status"] == "completed"
        assert body["completion_code"] == PAPER.completion.code
        assert body["redirect_url"] == str(PAPER.completion.redirect_url)
        assert body["trials_done"] == body["trials_total"] == 5

        admin = http.get("/api/admin/studies/paper_2x2/participants", headers=live.admin_headers)
        (row,) = admin.json()
        assert row["status"] == "completed"
        assert all(t["questionnaire"] for t in row["trials"] if not t["practice"])
        assert {t["planner"] for t in row["trials"][1:]} == {"fov_aware", "baseline"}
        events = http.get(f"/api/admin/trials/{trials[1]['trial_id']}/events", headers=live.admin_headers)
        assert [e["tick"] for e in events.json()["events"]] == [0, 1, 2]


def test_questionnaire_validation_and_repeat_posts(live: LiveServer) -> None:
    with live.client() as http:
        entry = enter(http, "paper_2x2", participant="q1")
        pid, auth = entry["participant_id"], bearer(entry["token"])
        http.post(f"/api/participants/{pid}/consent", headers=auth)
        practice, first = entry["trials"][0]["trial_id"], entry["trials"][1]["trial_id"]
        finish_trial_in_db(live.database_url, practice)
        finish_trial_in_db(live.database_url, first)
        url = f"/api/trials/{first}/questionnaire"

        bad = {**full_answers(), "trust": 9, "tlx_effort": 52, "bogus": 1}
        del bad["teammate"]
        rejected = http.post(url, headers=auth, json={"answers": bad})
        assert rejected.status_code == 422
        detail = rejected.json()["detail"]
        assert all(p["loc"][:2] == ["body", "answers"] and p["type"] == "questionnaire_answer" for p in detail)
        problems = {p["loc"][2]: p["msg"] for p in detail}
        assert set(problems) == {"trust", "tlx_effort", "bogus", "teammate"}
        assert problems["teammate"] == "required"

        optional_skipped = {k: v for k, v in full_answers().items() if k != "comments"}
        assert http.post(url, headers=auth, json={"answers": optional_skipped}).status_code == 201
        again = http.post(url, headers=auth, json={"answers": optional_skipped})
        assert again.status_code == 200 and again.json()["created"] is False
        changed = {**optional_skipped, "trust": 1}
        assert http.post(url, headers=auth, json={"answers": changed}).status_code == 409

        practice_q = http.post(f"/api/trials/{practice}/questionnaire", headers=auth, json={"answers": {}})
        assert practice_q.status_code == 409


def test_reentry_resumes_the_same_participant_and_assignment(live: LiveServer) -> None:
    with live.client() as http:
        first = enter(http, "paper_2x2", PROLIFIC_PID="same", SESSION_ID="a")
        http.post(f"/api/participants/{first['participant_id']}/consent", headers=bearer(first["token"]))
        second = enter(http, "paper_2x2", PROLIFIC_PID="same", SESSION_ID="b")
        assert second["resumed"] is True
        assert second["participant_id"] == first["participant_id"]
        assert second["trials"] == first["trials"]
        assert second["token"] != first["token"]
        # Both tokens work; the resumed participant is past consent already.
        for token in (first["token"], second["token"]):
            got = http.get(f"/api/participants/{first['participant_id']}", headers=bearer(token))
            assert got.status_code == 200 and got.json()["consented"] is True
        other = enter(http, "paper_2x2", PROLIFIC_PID="different")
        assert other["participant_id"] != first["participant_id"]


def test_entry_needs_an_identifying_recruitment_id(live: LiveServer) -> None:
    with live.client() as http:
        missing = http.post("/api/studies/paper_2x2/participants", json={"external_ids": {"STUDY_ID": "s"}})
        assert missing.status_code == 422
        [problem] = missing.json()["detail"]
        assert problem["loc"] == ["body", "external_ids"] and "PROLIFIC_PID" in problem["msg"]
        for ids in ({}, {"bad key": "x", "participant": "a"}, {"PROLIFIC_PID": "   "}):
            refused = http.post("/api/studies/paper_2x2/participants", json={"external_ids": ids})
            assert refused.status_code == 422, ids
            assert isinstance(refused.json()["detail"], list) and refused.json()["detail"], refused.text
        nowhere = http.post("/api/studies/nope/participants", json={"external_ids": {"participant": "a"}})
        assert nowhere.status_code == 404


def test_pages_and_health(live: LiveServer) -> None:
    with live.client() as http:
        health = http.get("/healthz").json()  # also names the instance and its live trials
        assert health["status"] == "ok" and health["live_trials"] == 0
        assert health["planner_decisions"] == health["planner_fallbacks"] == 0  # no trial has ticked yet
        assert health["planner_fallback_rate"] is None
        assert http.get("/docs").status_code == 200
        assert http.get("/study/nope").status_code == 404
        page = http.get("/study/paper_2x2")
        frontend = REPO / "frontend" / "participant.html"
        assert page.status_code == (200 if frontend.is_file() else 404)
        assert "text/html" in page.headers["content-type"]
