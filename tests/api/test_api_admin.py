"""The admin API: study configs and versions, participants, exclusion, events."""

from __future__ import annotations

from tests.utils.participants import bearer, enter
from tests.utils.server import REPO, LiveServer

DEMO = (REPO / "studies" / "demo.toml").read_text()


def test_list_and_read_studies(live: LiveServer) -> None:
    with live.client(headers=live.admin_headers) as http:
        studies = {s["slug"]: s for s in http.get("/api/admin/studies").json()}
        assert {"paper_2x2", "demo"} <= set(studies)
        assert studies["paper_2x2"]["version"] == 1
        assert studies["paper_2x2"]["origin"] == "file:paper_2x2.toml"
        detail = http.get("/api/admin/studies/paper_2x2").json()
        assert detail["config"]["factors"]["planner"] == ["fov_aware", "baseline"]
        assert len(detail["orders"]) == 4
        assert detail["source_text"].startswith("# The paper's user study")
        assert http.get("/api/admin/studies/nope").status_code == 404


def test_replacing_a_config_makes_a_version_and_keeps_enrolled_ones(live: LiveServer) -> None:
    with live.client() as http:
        early = enter(http, "demo", participant="early")
        admin = live.admin_headers
        same = http.put("/api/admin/studies/demo", headers=admin, json={"toml": DEMO})
        assert same.status_code == 200 and same.json()["changed"] is False

        changed_toml = DEMO.replace('layout = ["u_shaped_1", "island_1"]', 'layout = ["peninsula_1"]')
        changed = http.put("/api/admin/studies/demo", headers=admin, json={"toml": changed_toml})
        assert changed.status_code == 200, changed.text
        assert changed.json() == {
            "slug": "demo",
            "version": 2,
            "created": False,
            "changed": True,
            "warnings": [],
        }
        late = enter(http, "demo", participant="late")
        assert [t["layout"] for t in late["trials"]] == ["practice", "peninsula_1"]
        resumed = enter(http, "demo", participant="early")
        assert resumed["trials"] == early["trials"]
        assert len(early["trials"]) == 3

        rows = {
            p["external_ids"]["participant"]: p
            for p in http.get("/api/admin/studies/demo/participants", headers=admin).json()
        }
        assert (rows["early"]["study_version"], rows["late"]["study_version"]) == (1, 2)
        versions = http.get("/api/admin/studies/demo", headers=admin).json()["versions"]
        assert [(v["version"], v["participants"]) for v in versions] == [(1, 1), (2, 1)]


def test_new_study_through_the_api_json_form(live: LiveServer) -> None:
    config = {
        "slug": "pilot",
        "title": "Pilot",
        "consent": "c",
        "instructions": "i",
        "factors": {"planner": ["greedy"], "layout": ["island_2"]},
        "completion": {"code": "PILOT1"},
    }
    with live.client(headers=live.admin_headers) as http:
        created = http.put("/api/admin/studies/pilot", json={"config": config})
        assert created.status_code == 201 and created.json()["version"] == 1
        assert "pilot" in {s["slug"] for s in http.get("/api/admin/studies").json()}


def test_invalid_configs_are_refused_with_every_problem(live: LiveServer) -> None:
    with live.client(headers=live.admin_headers) as http:
        bad = DEMO.replace("kb_delay = 3", "kb_dealy = 3").replace('"island_1"', '"nowhere"')
        response = http.put("/api/admin/studies/demo", json={"toml": bad})
        assert response.status_code == 422
        problems = [p["msg"] for p in response.json()["detail"] if p["type"] == "study_config"]
        assert any("kb_dealy: unknown key" in p for p in problems), problems
        layout = http.put("/api/admin/studies/demo", json={"toml": DEMO.replace('"island_1"', '"nowhere"')})
        assert layout.status_code == 422
        assert "unknown layout 'nowhere'" in layout.text
        wrong_slug = http.put("/api/admin/studies/other", json={"toml": DEMO})
        assert wrong_slug.status_code == 422 and "does not match" in wrong_slug.text
        syntax = http.put("/api/admin/studies/demo", json={"toml": "slug = "})
        assert syntax.status_code == 422 and "not valid TOML" in syntax.text
        assert http.put("/api/admin/studies/demo", json={}).status_code == 422
        assert http.get("/api/admin/studies/demo").json()["version"] == 1


def test_exclusion_keeps_the_data_and_frees_the_slot(live: LiveServer) -> None:
    with live.client() as http:
        admin = live.admin_headers
        first = enter(http, "paper_2x2", participant="x1")
        fill = http.get("/api/admin/studies/paper_2x2/counterbalance", headers=admin).json()
        assert [o["counted"] for o in fill["orders"]] == [1, 0, 0, 0]
        excluded = http.post(
            f"/api/admin/participants/{first['participant_id']}/exclude",
            headers=admin,
            json={"reason": "failed the attention check"},
        )
        assert excluded.status_code == 200
        assert excluded.json()["status"] == "excluded"
        assert excluded.json()["exclusion_reason"] == "failed the attention check"
        fill = http.get("/api/admin/studies/paper_2x2/counterbalance", headers=admin).json()
        assert fill["orders"][0]["excluded"] == 1 and fill["orders"][0]["counted"] == 0
        # The freed order goes to the next participant; the excluded one's rows remain.
        nxt = enter(http, "paper_2x2", participant="x2")
        rows = {
            p["participant_id"]: p for p in http.get("/api/admin/studies/paper_2x2/participants", headers=admin).json()
        }
        assert rows[nxt["participant_id"]]["order_index"] == 0
        assert rows[first["participant_id"]]["excluded"] is True
        assert len(rows[first["participant_id"]]["trials"]) == 5
        # The excluded participant can still finish (they may still be paid).
        progress = http.get(f"/api/participants/{first['participant_id']}", headers=bearer(first["token"]))
        assert progress.status_code == 200
        missing = http.post("/api/admin/participants/p_none/exclude", headers=admin, json={"reason": "x"})
        assert missing.status_code == 404
        assert (
            http.post(
                f"/api/admin/participants/{first['participant_id']}/exclude",
                headers=admin,
                json={"reason": ""},
            ).status_code
            == 422
        )
