"""The client address behind the shipped proxy (issue 25, item 3).

deploy/haproxy.cfg passed a client's own X-Forwarded-For through and the app believed it from
127.0.0.1, so a script that sent a random one with each entry was never rate-limited. Now the
proxy drops it and sets the real peer's; the app believes the header only from
`--forwarded-allow-ips` (default none). Clients on 127.0.0.2/127.0.0.3 stand for two real
addresses behind the proxy.
"""

from __future__ import annotations

import secrets
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from steakhouse.cli.cluster import HAPROXY, LocalCluster

from tests.server.cluster_player import write_study
from tests.utils.server import live_server

BURST = 3
LIMITS = {"STEAKHOUSE_ENTRY_BURST": str(BURST), "STEAKHOUSE_ENTRY_RATE_PER_S": "0.01"}


def _spoofed_entries(base_url: str, *, n: int, source: str = "127.0.0.2") -> list[int]:
    """n entries from `source`, each claiming another X-Forwarded-For; their status codes."""
    transport = httpx.HTTPTransport(local_address=source)
    with httpx.Client(base_url=base_url, transport=transport, timeout=30.0) as http:
        codes = []
        for i in range(n):
            fake = f"10.{i % 250}.{secrets.randbelow(250)}.{secrets.randbelow(250)}"
            response = http.post(
                "/api/studies/short/participants",
                json={"external_ids": {"PROLIFIC_PID": f"spoof-{source}-{i}-{secrets.token_hex(3)}"}},
                headers={"X-Forwarded-For": fake, "Forwarded": f"for={fake}"},
            )
            codes.append(response.status_code)
        return codes


@pytest.fixture(scope="module")
def studies(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("xff-studies")
    write_study(directory, "short", 200)
    return directory


@pytest.fixture(scope="module")
def proxied(studies: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[LocalCluster]:
    if not Path(HAPROXY).exists():
        pytest.skip("needs Debian's haproxy (.ci/run installs it)")
    root = tmp_path_factory.mktemp("xff")
    url = f"sqlite:///{root / 'db.sqlite'}"
    with LocalCluster(
        url, instances=1, serve_args=["--studies-dir", str(studies)], env=LIMITS, workdir=root
    ) as cluster:
        yield cluster


def test_a_spoofed_forwarded_for_through_the_proxy_is_rate_limited(proxied: LocalCluster) -> None:
    codes = _spoofed_entries(proxied.base_url, n=BURST + 4)
    assert codes[:BURST] == [201] * BURST
    assert set(codes[BURST:]) == {429}, codes


def test_behind_the_proxy_each_real_address_has_its_own_bucket(proxied: LocalCluster) -> None:
    # 127.0.0.3 has its own bucket: the app sees the peer address the proxy forwards, not one
    # shared proxy address.
    assert _spoofed_entries(proxied.base_url, n=BURST, source="127.0.0.3") == [201] * BURST


def test_the_app_believes_no_forwarded_header_by_default(studies: Path, tmp_path: Path) -> None:
    with live_server(f"sqlite:///{tmp_path / 'db.sqlite'}", studies_dir=studies, env=LIMITS) as server:
        codes = _spoofed_entries(server.base_url, n=BURST + 2, source="127.0.0.1")
    assert codes[:BURST] == [201] * BURST
    assert set(codes[BURST:]) == {429}, codes
