"""Request limits against a real server: body limits per route class answered before the body is
read, header size, validation errors that do not echo input, Allow on 405/OPTIONS, the entry
rate limit, token pruning on re-entry."""

from __future__ import annotations

import asyncio
import json
import socket
import time
from collections.abc import AsyncIterator, Iterator
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import pytest
from sqlalchemy import func, select
from steakhouse.server.limits import DRAIN_BYTES
from steakhouse.store import participants as participant_store
from steakhouse.store.db import Database
from steakhouse.store.models import ParticipantToken

from tests.utils.db import fresh_database
from tests.utils.participants import bearer, enter
from tests.utils.server import LiveServer, live_server

ENTRY = "/api/studies/demo/participants"
SMALL, UPLOAD = 16 * 1024, 1024 * 1024


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    with fresh_database("sqlite", tmp_path_factory.mktemp("limits")) as url, live_server(url) as live:
        yield live


def raw_exchange(live: LiveServer, data: bytes, *, timeout: float = 10.0) -> tuple[bytes, float]:
    """Sends raw bytes on a fresh connection; returns what came back until the server closed
    it (or `timeout`), and the seconds until the first byte of the answer."""
    address = urlsplit(live.base_url)
    with socket.create_connection((address.hostname, address.port), timeout=timeout) as sock:
        start = time.monotonic()
        sock.sendall(data)
        chunks: list[bytes] = []
        first: float | None = None
        try:
            while chunk := sock.recv(65536):
                first = first if first is not None else time.monotonic() - start
                chunks.append(chunk)
        except ConnectionResetError:  # the server closed with our unread bytes still queued
            pass
    return b"".join(chunks), first if first is not None else timeout


def test_a_declared_length_over_the_limit_is_refused_on_the_headers(server: LiveServer) -> None:
    # The lie from the attack: a billion bytes announced, 19 sent. The answer must not wait.
    head = (
        f"POST {ENTRY} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 1000000000\r\n\r\n"
    ).encode()
    answer, seconds = raw_exchange(server, head + b'{"external_ids":{}}')
    assert answer.startswith(b"HTTP/1.1 413 "), answer[:200]
    assert b"connection: close" in answer.lower()
    assert seconds < 2.0
    assert json.loads(answer.split(b"\r\n\r\n", 1)[1])["detail"].startswith("request body too large")


@pytest.mark.parametrize("chunked", [False, True])
def test_an_async_client_reads_the_413_of_a_large_body(server: LiveServer, chunked: bool) -> None:
    # httpx's AsyncClient writes the whole body before it reads: when the server closed at
    # once, the unread bytes made the close a reset and the client got ReadError, not the 413.
    payload = b'{"external_ids": {"participant": "a"}, "pad": "' + b"x" * (4 * 1024 * 1024) + b'"}'

    async def chunks() -> AsyncIterator[bytes]:
        for start in range(0, len(payload), 65536):
            yield payload[start : start + 65536]

    async def post() -> httpx.Response:
        async with httpx.AsyncClient(base_url=server.base_url, timeout=30.0) as http:
            content = chunks() if chunked else payload
            return await http.post(ENTRY, content=content, headers={"Content-Type": "application/json"})

    response = asyncio.run(post())
    assert response.status_code == 413
    assert response.json()["detail"].startswith("request body too large")


def test_body_limits_per_route_class(server: LiveServer) -> None:
    with server.client() as http:
        padded = {"external_ids": {"participant": "x", "NOTE": "a" * 100}, "pad": "b" * SMALL}
        assert http.post(ENTRY, json=padded).status_code == 413
        # Under the limit the same route parses (and refuses the extra key with a 422).
        assert http.post(ENTRY, json={**padded, "pad": "b" * 100}).status_code == 422
        # The study upload takes up to 1 MiB: 200 KB reach the config check (422 lists problems).
        upload = http.put("/api/admin/studies/big", json={"toml": "# " + "c" * 200_000}, headers=server.admin_headers)
        assert upload.status_code == 422 and upload.json()["detail"][0]["type"] == "study_config"
        over = http.put("/api/admin/studies/big", json={"toml": "c" * UPLOAD}, headers=server.admin_headers)
        assert over.status_code == 413
        # Other admin routes are in the small class.
        exclude = http.post(
            "/api/admin/participants/p_x/exclude", json={"reason": "r" * SMALL}, headers=server.admin_headers
        )
        assert exclude.status_code == 413


def test_a_chunked_body_is_counted_and_cut_off(server: LiveServer) -> None:
    sent = 0
    total = 4 * DRAIN_BYTES  # past what the server drains after its 413

    def body() -> Iterator[bytes]:  # no Content-Length: httpx sends it chunked
        nonlocal sent
        yield b'{"external_ids": {"participant": "c"}, "pad": "'
        for _ in range(total // 65536):
            sent += 65536
            yield b"x" * 65536
        yield b'"}'

    with server.client() as http:
        try:
            response = http.post(ENTRY, content=body(), headers={"Content-Type": "application/json"})
        except httpx.TransportError:  # the server may close before the client is done writing
            response = None
    if response is not None:
        assert response.status_code == 413
    assert sent < total  # the upload was broken off, not read to the end
    with server.client() as http:
        assert http.get("/healthz").status_code == 200


def test_oversized_headers_are_refused(server: LiveServer) -> None:
    request = b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " + b"x" * 200_000 + b"\r\n\r\n"
    answer, _ = raw_exchange(server, request)
    assert answer.startswith(b"HTTP/1.1 400 "), answer[:200]
    normal = b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\nX-Ok: " + b"x" * 8_000 + b"\r\n\r\n"
    assert raw_exchange(server, normal)[0].startswith(b"HTTP/1.1 200 ")


def test_validation_errors_are_a_list_without_the_input(server: LiveServer) -> None:
    secret = "s3cr3t-" + "v" * 5000
    with server.client() as http:
        cases = [
            {"external_ids": {}},
            {"external_ids": {"participant": "ok", secret: "x"}},
            {"external_ids": {"participant": 12345}},
            {"external_ids": {"participant": "ok"}, "extra": secret},
            {"external_ids": [secret]},
        ]
        for body in cases:
            response = http.post(ENTRY, json=body)
            assert response.status_code == 422, body
            detail = response.json()["detail"]
            assert isinstance(detail, list) and detail
            for item in detail:
                assert set(item) == {"loc", "msg", "type"}, item
            # At most a short piece of a dict key (in `loc`); never the value or the long input.
            assert "v" * 100 not in response.text and len(response.text) < 1000, response.text
        broken = http.post(ENTRY, content=b'{"external_ids": ', headers={"Content-Type": "application/json"})
        assert broken.status_code == 422 and broken.json()["detail"][0]["type"] == "json_invalid"


def test_allow_lists_every_method_of_the_path(server: LiveServer) -> None:
    with server.client(headers=server.admin_headers) as http:
        options = http.options("/api/admin/studies/demo")
        assert options.status_code == 204
        assert {m.strip() for m in options.headers["allow"].split(",")} == {"GET", "PUT", "OPTIONS"}
        wrong = http.delete("/api/admin/studies/demo")
        assert wrong.status_code == 405
        assert {m.strip() for m in wrong.headers["allow"].split(",")} == {"GET", "PUT", "OPTIONS"}
        assert "POST" in http.options(ENTRY).headers["allow"]
        assert http.options("/api/nowhere").status_code == 404


def test_openapi_documents_the_error_answers(server: LiveServer) -> None:
    with server.client() as http:
        spec = http.get("/openapi.json").json()
    paths = spec["paths"]
    entry = paths["/api/studies/{slug}/participants"]["post"]["responses"]
    assert {"404", "413", "422", "429"} <= set(entry)
    assert "Retry-After" in entry["429"]["headers"]
    for path, operations in paths.items():
        for method, operation in operations.items():
            responses = operation["responses"]
            if path.startswith("/api/admin/"):
                assert "401" in responses, (method, path)
            if "requestBody" in operation:
                assert "413" in responses, (method, path)
            if "422" in responses:
                schema = responses["422"]["content"]["application/json"]["schema"]
                assert schema == {"$ref": "#/components/schemas/ValidationErrorPublic"}, (method, path)
    problem = spec["components"]["schemas"]["Problem"]
    assert set(problem["properties"]) == {"loc", "msg", "type"}
    ids = spec["components"]["schemas"]["EntryCreate"]["properties"]["external_ids"]
    assert ids["additionalProperties"] is False and ids["patternProperties"]
    assert {tuple(c["required"]) for c in ids["anyOf"]} == {("PROLIFIC_PID",), ("participant",)}


def test_reentry_keeps_only_the_latest_tokens(server: LiveServer) -> None:
    with server.client() as http:
        entries = [enter(http, "demo", PROLIFIC_PID="again") for _ in range(8)]
        pid = entries[0]["participant_id"]
        assert {e["participant_id"] for e in entries} == {pid}
        answers = [http.get(f"/api/participants/{pid}", headers=bearer(e["token"])).status_code for e in entries]
    assert answers == [401, 401, 401, 200, 200, 200, 200, 200]
    db = Database(server.database_url)
    try:
        with db.session() as session:
            count = session.scalar(
                select(func.count()).select_from(ParticipantToken).where(ParticipantToken.participant_id == pid)
            )
            assert count == 5
            assert participant_store.get_participant(session, participant_id=pid) is not None
    finally:
        db.dispose()


def test_entry_rate_limit_answers_429_with_retry_after(tmp_path: Path) -> None:
    env = {"STEAKHOUSE_ENTRY_RATE_PER_S": "0.2", "STEAKHOUSE_ENTRY_BURST": "3"}
    with fresh_database("sqlite", tmp_path) as url, live_server(url, env=env) as live, live.client() as http:
        codes = [http.post(ENTRY, json={"external_ids": {"participant": f"r{k}"}}).status_code for k in range(3)]
        assert codes == [201, 201, 201]
        refused = http.post(ENTRY, json={"external_ids": {"participant": "r3"}})
        assert refused.status_code == 429
        assert 1 <= int(refused.headers["retry-after"]) <= 5
        assert isinstance(refused.json()["detail"], str)
        # Other routes are not limited.
        assert http.get("/api/studies/demo").status_code == 200
