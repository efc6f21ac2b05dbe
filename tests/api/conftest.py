"""Fixtures for the HTTP tests: a fresh database per test and a live server on it.

`live` runs the real `steakhouse serve` (uvicorn, subprocess) on a fresh database, once per
backend (SQLite, PostgreSQL), loading the repository's studies/ and layouts/.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.utils.db import fresh_database
from tests.utils.server import LiveServer, live_server


@pytest.fixture(params=["sqlite", "postgres"])
def fresh_db_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    pg = request.getfixturevalue("pg_url") if request.param == "postgres" else None
    with fresh_database(request.param, tmp_path, pg) as url:
        yield url


@pytest.fixture
def postgres_db_url(pg_url: str, tmp_path: Path) -> Iterator[str]:
    with fresh_database("postgres", tmp_path, pg_url) as url:
        yield url


@pytest.fixture
def live(fresh_db_url: str) -> Iterator[LiveServer]:
    with live_server(fresh_db_url) as server:
        yield server
