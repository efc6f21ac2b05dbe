"""Security headers on every answer (issue 25, item 7): a strict CSP with frame-ancestors 'none',
nosniff, no referrer, X-Frame-Options; HSTS only over TLS (as a trusted proxy reports it).

Every GET path of the OpenAPI (with placeholder parameters: 401/404/422 answers count too), the
pages, the static files, the docs and a 404 are checked, so a new route cannot go without.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from steakhouse.server.security_headers import CSP, DOCS_CSP, DOCS_PATHS

from tests.utils.server import LiveServer, live_server

EXPECTED = {
    "x-content-type-options": "nosniff",
    "x-frame-options": "DENY",
    "referrer-policy": "no-referrer",
}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    root = tmp_path_factory.mktemp("headers")
    # Loopback is the "proxy" here, so X-Forwarded-Proto decides the scheme the app sees.
    extra = ["--forwarded-allow-ips", "127.0.0.1"]
    with live_server(f"sqlite:///{root / 'db.sqlite'}", extra_args=extra) as live:
        yield live


def _paths(http: httpx.Client) -> list[str]:
    spec = http.get("/openapi.json").json()
    gets = [path for path, ops in spec["paths"].items() if "get" in ops]
    pages = ["/admin", "/study/demo", "/study/no-such-study", "/static/js/admin/main.js", "/static/css/app.css"]
    return [re.sub(r"\{[^}]+\}", "demo", path) for path in gets] + pages + sorted(DOCS_PATHS) + ["/nothing-here"]


def _check(response: httpx.Response, *, tls: bool) -> None:
    headers = response.headers
    path = response.request.url.path
    for name, value in EXPECTED.items():
        assert headers.get(name) == value, (path, name, headers.get(name))
    csp = headers.get("content-security-policy")
    assert csp == (DOCS_CSP if path in DOCS_PATHS else CSP), (path, csp)
    assert "frame-ancestors 'none'" in csp
    assert ("strict-transport-security" in headers) == tls, (path, tls)


def test_every_answer_carries_the_headers(server: LiveServer) -> None:
    with server.client() as http:
        paths = _paths(http)
        assert len(paths) > 15
        for path in paths:
            for auth in ({}, server.admin_headers):
                _check(http.get(path, headers=auth), tls=False)
        # The guards' own answers too: a 413 and a URL refused for a control character.
        _check(http.post("/api/studies/demo/participants", content=b"x" * 20_000), tls=False)
        _check(http.get("/api/studies/a%00b"), tls=False)


def test_hsts_only_over_tls(server: LiveServer) -> None:
    with server.client() as http:
        for path in ("/admin", "/study/demo", "/api/studies/demo", "/healthz"):
            _check(http.get(path, headers={"X-Forwarded-Proto": "https"}), tls=True)
            _check(http.get(path), tls=False)


def test_the_csp_allows_no_inline_script_and_no_other_origin() -> None:
    directives = dict(d.strip().split(" ", 1) for d in CSP.split(";"))
    assert directives["script-src"] == "'self'"
    assert "'unsafe-inline'" not in CSP and "'unsafe-eval'" not in CSP
    assert "http" not in CSP  # no other origin
    assert directives["frame-ancestors"] == "'none'"
    assert directives["object-src"] == "'none'"


def test_the_pages_have_no_inline_script_style_or_handler() -> None:
    frontend = Path(__file__).resolve().parents[2] / "frontend"
    for page in frontend.glob("*.html"):
        text = page.read_text(encoding="utf-8")
        assert not re.search(r"<script(?![^>]*\bsrc=)[^>]*>", text), page
        assert not re.search(r"<style\b", text), page
        assert not re.search(r"\s(on[a-z]+|style)\s*=", text), page
    for script in (frontend / "js").rglob("*.js"):
        text = script.read_text(encoding="utf-8")
        # Styles only through the CSSOM (el.style.x = ...), never a style attribute or element.
        assert not re.search(r"setAttribute\(\s*[\"'](style|on[a-z]+)[\"']", text), script
        assert not re.search(r"\.innerHTML\s*=|\beval\(|new Function\(", text), script
