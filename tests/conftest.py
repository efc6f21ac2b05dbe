"""Shared fixtures: database URLs for SQLite and the real PostgreSQL server.

PostgreSQL tests use STEAKHOUSE_TEST_PG_URL (default: the local trust-auth server). Each test
session creates its own database and drops it at the end, so parallel or repeated runs never see
each other's rows. Without a reachable server the PostgreSQL cases skip, unless
STEAKHOUSE_REQUIRE_POSTGRES=1 (CI), where they fail instead.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PG_URL = os.environ.get("STEAKHOUSE_TEST_PG_URL", "postgresql+psycopg://root@127.0.0.1:5432/test")


def _pg_admin_connect():
    import psycopg

    dsn = PG_URL.replace("postgresql+psycopg://", "postgresql://")
    return psycopg.connect(dsn, autocommit=True, connect_timeout=3)


@pytest.fixture(scope="session")
def pg_url() -> Iterator[str]:
    """A fresh, empty PostgreSQL database for this test session."""
    try:
        admin = _pg_admin_connect()
    except Exception as exc:  # server down or not installed
        if os.environ.get("STEAKHOUSE_REQUIRE_POSTGRES") == "1":
            pytest.fail(f"PostgreSQL required but unreachable at {PG_URL}: {exc}")
        pytest.skip(f"PostgreSQL unreachable at {PG_URL}: {exc}")
    name = f"steakhouse_test_{secrets.token_hex(4)}"
    with admin:
        admin.execute(f'CREATE DATABASE "{name}"')
    base = PG_URL.rsplit("/", 1)[0]
    try:
        yield f"{base}/{name}"
    finally:
        with _pg_admin_connect() as admin:
            admin.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


@pytest.fixture
def sqlite_url(tmp_path: Path) -> str:
    return f"sqlite:///{tmp_path / 'steakhouse.db'}"


@pytest.fixture(params=["sqlite", "postgres"])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """Each test using this runs once per database backend."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'steakhouse.db'}"
    return request.getfixturevalue("pg_url")


@pytest.fixture(scope="session")
def artifacts_dir() -> Path:
    path = REPO / "test-artifacts"
    path.mkdir(exist_ok=True)
    return path
