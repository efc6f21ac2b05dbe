"""Security headers on every response: a strict Content-Security-Policy, no framing, no MIME
sniffing, no referrer, and HSTS when the request came over TLS.

The pages (frontend/) load only same-origin modules and styles and set no inline script, style
attribute or handler attribute (styles change through the CSSOM, which CSP allows), so the
policy needs no 'unsafe-inline'. Two exceptions, each as narrow as it can be:
- the analysis report (analysis/report.py) carries one fixed <style>: allowed by its hash; the
  dashboard opens the report as a blob: document, which inherits the dashboard's policy;
- FastAPI's /docs and /redoc pages load Swagger UI / ReDoc from their CDN with an inline
  bootstrap script: those two paths get a policy that allows exactly that.
`frame-ancestors 'none'` (and X-Frame-Options for older browsers) keeps the dashboard and the
participant pages out of other sites' frames; participant URLs carry recruitment ids, so no
page sends a Referer.
"""

from __future__ import annotations

import base64
import hashlib

from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from steakhouse.analysis.report import REPORT_CSS


def _sha256_source(text: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode()).digest()).decode() + "'"


def _policy(**directives: str) -> str:
    return "; ".join(f"{name.replace('_', '-')} {value}" for name, value in directives.items())


CSP = _policy(
    default_src="'self'",
    script_src="'self'",
    style_src=f"'self' {_sha256_source(REPORT_CSS)}",
    # The report's plots are data: URIs; the renderers draw canvases (blob: for textures).
    img_src="'self' data: blob:",
    font_src="'self'",
    # 'self' covers the same origin's ws:/wss: (CSP Level 3).
    connect_src="'self'",
    worker_src="'self' blob:",
    object_src="'none'",
    base_uri="'none'",
    form_action="'self'",
    frame_ancestors="'none'",
)
_CDN = "https://cdn.jsdelivr.net"
DOCS_CSP = _policy(
    default_src="'self'",
    script_src=f"'self' {_CDN} 'unsafe-inline'",
    style_src=f"'self' {_CDN} 'unsafe-inline'",
    img_src="'self' data: https://fastapi.tiangolo.com",
    worker_src="'self' blob:",
    connect_src="'self'",
    object_src="'none'",
    base_uri="'none'",
    frame_ancestors="'none'",
)
DOCS_PATHS = frozenset({"/docs", "/redoc", "/docs/oauth2-redirect"})
HSTS = "max-age=31536000"

_COMMON = {
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "no-referrer",
    "Cross-Origin-Opener-Policy": "same-origin",
}


def headers_for(path: str, scheme: str) -> dict[str, str]:
    """The headers a response to this path gets (scheme: the request's, after a trusted proxy)."""
    out = {"Content-Security-Policy": DOCS_CSP if path in DOCS_PATHS else CSP, **_COMMON}
    if scheme == "https":
        out["Strict-Transport-Security"] = HSTS
    return out


class SecurityHeadersMiddleware:
    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        extra = headers_for(scope["path"], scope.get("scheme", "http"))

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                for name, value in extra.items():
                    headers.setdefault(name, value)
            await send(message)

        await self.app(scope, receive, send_with_headers)
