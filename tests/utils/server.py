"""A real `steakhouse serve` in a subprocess, for tests that speak HTTP/websocket to it.

    from tests.utils.server import live_server

    with live_server(database_url) as server:          # waits until /healthz answers 200
        with server.client() as http:                   # httpx.Client on server.base_url
            http.get("/healthz")
        server.admin_headers                             # {"Authorization": "Bearer <admin>"}
        server.ws_url("/ws/trials/t_1?token=...")       # ws://host:port/...

It runs `python -m steakhouse.cli.main serve --database-url URL --port 0 ...` with
STEAKHOUSE_ADMIN_TOKEN set (a fresh random one unless given), lets uvicorn pick a free port and
reads it from the log, and on exit sends SIGTERM (then SIGKILL after a grace period). The
server's log is at `server.log_path`; on a startup failure the error quotes it.
"""

from __future__ import annotations

import os
import re
import secrets
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import httpx
from steakhouse.cli.cluster import stop_process

REPO = Path(__file__).resolve().parents[2]
_RUNNING = re.compile(r"Uvicorn running on (http://\S+)")


@dataclass
class LiveServer:
    base_url: str
    admin_token: str
    database_url: str
    log_path: Path
    process: subprocess.Popen[bytes] = field(repr=False)

    @property
    def admin_headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.admin_token}"}

    def client(self, **kwargs: object) -> httpx.Client:
        kwargs.setdefault("timeout", 30.0)
        return httpx.Client(base_url=self.base_url, **kwargs)  # type: ignore[arg-type]

    def ws_url(self, path: str) -> str:
        return self.base_url.replace("http://", "ws://", 1) + path

    def log_text(self) -> str:
        return self.log_path.read_text(encoding="utf-8", errors="replace")


def _wait_for_start(proc: subprocess.Popen[bytes], log_path: Path, timeout: float) -> str:
    deadline = time.monotonic() + timeout
    base_url: str | None = None
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(
                f"steakhouse serve exited with {proc.returncode} during startup:\n"
                + log_path.read_text(errors="replace")
            )
        if base_url is None:
            match = _RUNNING.search(log_path.read_text(errors="replace"))
            if match:
                base_url = match.group(1)
        if base_url is not None:
            try:
                if httpx.get(f"{base_url}/healthz", timeout=2.0).status_code == 200:
                    return base_url
            except httpx.TransportError:
                pass
        time.sleep(0.05)
    raise TimeoutError(f"steakhouse serve not healthy after {timeout}s:\n" + log_path.read_text(errors="replace"))


@contextmanager
def live_server(
    database_url: str,
    *,
    admin_token: str | None = None,
    studies_dir: Path | None = None,
    data_dir: Path | None = None,
    tick_hz: float | None = None,
    extra_args: Sequence[str] = (),
    env: Mapping[str, str] | None = None,
    startup_timeout: float = 180.0,  # python -m steakhouse took over 60 s at load 38
) -> Iterator[LiveServer]:
    """Run the server on `database_url` until the block ends.

    `admin_token=""` starts it without STEAKHOUSE_ADMIN_TOKEN (so it generates one and prints
    it; then `admin_token` on the result is "" and the test reads the log).
    """
    token = secrets.token_urlsafe(24) if admin_token is None else admin_token
    workdir = Path(tempfile.mkdtemp(prefix="steakhouse-live-"))
    log_path = workdir / "server.log"
    args = [
        sys.executable,
        "-m",
        "steakhouse.cli.main",
        "serve",
        "--database-url",
        database_url,
        "--port",
        "0",
        "--data-dir",
        str(data_dir or workdir / "data"),
    ]
    if studies_dir is not None:
        args += ["--studies-dir", str(studies_dir)]
    if tick_hz is not None:
        args += ["--tick-hz", str(tick_hz)]
    args += list(extra_args)
    child_env = {k: v for k, v in os.environ.items() if k != "STEAKHOUSE_ADMIN_TOKEN"}
    child_env["PYTHONUNBUFFERED"] = "1"
    if token:
        child_env["STEAKHOUSE_ADMIN_TOKEN"] = token
    child_env.update(env or {})
    with log_path.open("wb") as log:
        proc = subprocess.Popen(args, cwd=REPO, env=child_env, stdout=log, stderr=subprocess.STDOUT)
    try:
        base_url = _wait_for_start(proc, log_path, startup_timeout)
        yield LiveServer(
            base_url=base_url,
            admin_token=token,
            database_url=database_url,
            log_path=log_path,
            process=proc,
        )
    finally:
        stop_process(proc)
