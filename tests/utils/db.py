"""Fresh, empty databases for one test each, on SQLite or the PostgreSQL test server.

`fresh_database(kind, tmp_path, pg_url)` yields a SQLAlchemy URL: a new SQLite file, or a new
PostgreSQL database created next to the session's `pg_url` one (same server) and dropped
afterwards, so tests that count rows never see each other's.
"""

from __future__ import annotations

import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import psycopg


def _admin_dsn(pg_url: str) -> str:
    return pg_url.replace("postgresql+psycopg://", "postgresql://", 1)


@contextmanager
def fresh_postgres(pg_url: str) -> Iterator[str]:
    name = f"steakhouse_t_{secrets.token_hex(5)}"
    with psycopg.connect(_admin_dsn(pg_url), autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    try:
        yield f"{pg_url.rsplit('/', 1)[0]}/{name}"
    finally:
        with psycopg.connect(_admin_dsn(pg_url), autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


@contextmanager
def fresh_database(kind: str, tmp_path: Path, pg_url: str | None = None) -> Iterator[str]:
    if kind == "sqlite":
        path = tmp_path / f"steakhouse-{secrets.token_hex(4)}.db"
        yield f"sqlite:///{path}"
        return
    if pg_url is None:
        raise ValueError("a PostgreSQL database needs the pg_url fixture")
    with fresh_postgres(pg_url) as url:
        yield url
