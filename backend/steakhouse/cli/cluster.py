"""`steakhouse cluster`: N `steakhouse serve` instances and HAProxy on loopback, one PostgreSQL.

For a demo of the several-instances setup (README "Several instances") and for the tests and
bench/soak.py, which drive the same `LocalCluster`. Instance i listens on 127.0.0.1:<free port>
as `node<i>`; HAProxy (deploy/haproxy.cfg, rendered for these ports) listens on --port. The
first instance starts alone (it migrates the database), the others after it. Ctrl-C stops all.
In production use deploy/docker-compose.cluster.yml or your own process manager instead.
"""

from __future__ import annotations

import argparse
import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import psycopg
from sqlalchemy.engine import make_url

from steakhouse.repo import REPO_ROOT

HAPROXY = "/usr/sbin/haproxy"
HAPROXY_CONFIG = REPO_ROOT / "deploy" / "haproxy.cfg"
SERVERS_MARK = "# @servers"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def render_haproxy(template: str, *, bind: str, servers: Mapping[str, int]) -> str:
    """deploy/haproxy.cfg for loopback: `bind` for the proxy, one `server` line per instance
    (name -> port) where the file has its docker `server-template` lines."""
    lines = []
    for line in template.splitlines():
        if line.rstrip().endswith(SERVERS_MARK):
            indent = line[: len(line) - len(line.lstrip())]
            lines += [f"{indent}server {name} 127.0.0.1:{port}" for name, port in servers.items()]
        else:
            lines.append(line)
    return "\n".join(lines).replace('"${STEAKHOUSE_PROXY_BIND}"', bind) + "\n"


def ensure_postgres_database(url: str) -> None:
    """Create the URL's PostgreSQL database when it does not exist yet (a demo's first run)."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "postgresql" or not parsed.database:
        raise SystemExit(f"steakhouse cluster: needs a PostgreSQL --database-url, got {parsed.get_backend_name()}")
    admin = parsed.set(drivername="postgresql", database="postgres").render_as_string(hide_password=False)
    with psycopg.connect(admin, autocommit=True) as conn:
        exists = conn.execute("SELECT 1 FROM pg_database WHERE datname = %s", (parsed.database,)).fetchone()
        if not exists:
            conn.execute(f'CREATE DATABASE "{parsed.database}"')


def wait_healthy(url: str, process: subprocess.Popen[bytes], log_path: Path, *, timeout: float) -> None:
    """Until `url`/healthz answers 200; raises with the process's log if it exits or times out."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"{process.args!r} exited with {process.returncode}:\n{log_path.read_text()}")
        try:
            if httpx.get(f"{url}/healthz", timeout=2.0).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.1)
    raise TimeoutError(f"{url} not healthy after {timeout}s:\n{log_path.read_text()}")


def stop_process(process: subprocess.Popen[bytes], grace: float = 10.0) -> None:
    """SIGTERM, then SIGKILL after `grace` seconds."""
    if process.poll() is not None:
        return
    process.send_signal(signal.SIGTERM)
    try:
        process.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(timeout=grace)


@dataclass
class Instance:
    name: str
    port: int
    log_path: Path
    process: subprocess.Popen[bytes] | None = field(default=None, repr=False)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"


class LocalCluster:
    def __init__(
        self,
        database_url: str,
        *,
        instances: int = 3,
        proxy_port: int = 0,
        workdir: Path | None = None,
        admin_token: str | None = None,
        serve_args: Sequence[str] = (),
        env: Mapping[str, str] | None = None,
        proxy: bool = True,
    ) -> None:
        if instances < 1:
            raise ValueError("a cluster needs at least one instance")
        self.database_url = database_url
        self.workdir = workdir or Path(tempfile.mkdtemp(prefix="steakhouse-cluster-"))
        self.admin_token = admin_token or secrets.token_urlsafe(24)
        self.serve_args, self.env = list(serve_args), dict(env or {})
        self.proxy_port = proxy_port or free_port()
        names = [f"node{i}" for i in range(1, instances + 1)]
        self.instances = {name: Instance(name, free_port(), self.workdir / f"{name}.log") for name in names}
        self.proxy: subprocess.Popen[bytes] | None = None
        self.with_proxy = proxy

    @property
    def base_url(self) -> str:
        """The proxy's URL (the only instance's, without a proxy)."""
        if not self.with_proxy:
            return next(iter(self.instances.values())).url
        return f"http://127.0.0.1:{self.proxy_port}"

    # -- instances -----------------------------------------------------------------------------
    def start_instance(self, name: str, *, timeout: float = 180.0) -> None:
        node = self.instances[name]
        args = [
            sys.executable, "-m", "steakhouse.cli.main", "serve",
            "--database-url", self.database_url,
            "--port", str(node.port),
            "--instance-id", name,
            "--data-dir", str(self.workdir / name),
            # HAProxy runs on loopback: its X-Forwarded-For (the real peer) is believed.
            *(["--forwarded-allow-ips", "127.0.0.1"] if self.with_proxy else []),
            *self.serve_args,
        ]  # fmt: skip
        env = {**os.environ, "PYTHONUNBUFFERED": "1", "STEAKHOUSE_ADMIN_TOKEN": self.admin_token, **self.env}
        with node.log_path.open("ab") as log:
            node.process = subprocess.Popen(args, cwd=REPO_ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
        wait_healthy(node.url, node.process, node.log_path, timeout=timeout)

    def stop_instance(self, name: str, *, grace: float = 15.0) -> None:
        """A graceful stop (SIGTERM: trials pause, rows are written, leases freed)."""
        process = self.instances[name].process
        if process is not None:
            stop_process(process, grace)

    def signal_instance(self, name: str, sig: signal.Signals) -> None:
        """SIGKILL (a crash), SIGSTOP / SIGCONT (a frozen process) ..."""
        process = self.instances[name].process
        assert process is not None
        process.send_signal(sig)
        if sig == signal.SIGKILL:
            process.wait(timeout=10)

    # -- the whole cluster ---------------------------------------------------------------------
    def start(self) -> None:
        names = list(self.instances)
        self.start_instance(names[0])  # migrates the database; the others find it ready
        for name in names[1:]:
            self.start_instance(name)
        if self.with_proxy:
            self.start_proxy()

    def start_proxy(self, *, timeout: float = 30.0) -> None:
        config = self.workdir / "haproxy.cfg"
        servers = {name: node.port for name, node in self.instances.items()}
        config.write_text(
            render_haproxy(HAPROXY_CONFIG.read_text(), bind=f"127.0.0.1:{self.proxy_port}", servers=servers)
        )
        log_path = self.workdir / "haproxy.log"
        with log_path.open("ab") as log:
            self.proxy = subprocess.Popen([HAPROXY, "-db", "-f", str(config)], stdout=log, stderr=subprocess.STDOUT)
        wait_healthy(self.base_url, self.proxy, log_path, timeout=timeout)

    def stop(self) -> None:
        if self.proxy is not None and self.proxy.poll() is None:
            self.proxy.terminate()
            self.proxy.wait(timeout=10)
        for name, node in self.instances.items():
            if node.process is not None and node.process.poll() is None:
                node.process.send_signal(signal.SIGCONT)  # a frozen one cannot stop otherwise
                self.stop_instance(name)

    def __enter__(self) -> LocalCluster:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *_: object) -> None:
        self.stop()


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "cluster",
        help="run N instances and HAProxy on loopback (demo)",
        description=(
            "Run several `steakhouse serve` instances on one PostgreSQL behind HAProxy on loopback, to "
            "show (and test) trials moving between instances. Needs haproxy installed."
        ),
    )
    parser.add_argument("--instances", type=int, default=3, help="server instances behind the proxy (default 3)")
    parser.add_argument("--port", type=int, default=8080, help="the proxy's port (default 8080)")
    parser.add_argument(
        "--database-url",
        default=os.environ.get("STEAKHOUSE_DATABASE_URL", "postgresql+psycopg://root@127.0.0.1:5432/steakhouse"),
        help="PostgreSQL (created if missing); default STEAKHOUSE_DATABASE_URL or the local server's 'steakhouse'",
    )
    parser.add_argument("--tick-hz", type=float, default=None, help="override every study's tick rate")
    parser.add_argument("--studies-dir", type=Path, default=None, help="study configs (default the repo's studies/)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not Path(HAPROXY).exists():
        print(f"steakhouse cluster: needs Debian's haproxy at {HAPROXY} (apt-get install haproxy)", file=sys.stderr)
        return 1
    ensure_postgres_database(args.database_url)
    serve_args = []
    if args.tick_hz is not None:
        serve_args += ["--tick-hz", str(args.tick_hz)]
    if args.studies_dir is not None:
        serve_args += ["--studies-dir", str(args.studies_dir)]
    token = os.environ.get("STEAKHOUSE_ADMIN_TOKEN") or secrets.token_urlsafe(24)
    cluster = LocalCluster(
        args.database_url, instances=args.instances, proxy_port=args.port, admin_token=token, serve_args=serve_args
    )
    with cluster:
        print(f"proxy:       {cluster.base_url}/  (participants, admin: {cluster.base_url}/admin)")
        for node in cluster.instances.values():
            print(f"{node.name}:       {node.url}  log {node.log_path}")
        print(f"admin token: {token}")
        print("Ctrl-C stops every instance and the proxy.")
        try:
            while all(n.process is not None and n.process.poll() is None for n in cluster.instances.values()):
                time.sleep(0.5)
            print("steakhouse cluster: an instance exited; stopping", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            return 0
