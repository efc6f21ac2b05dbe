"""A fresh, migrated database per test, on SQLite and on PostgreSQL."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from steakhouse.store.db import Database
from steakhouse.store.migrate import upgrade

from tests.utils.db import fresh_database


@pytest.fixture(params=["sqlite", "postgres"])
def empty_db_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    pg = request.getfixturevalue("pg_url") if request.param == "postgres" else None
    with fresh_database(request.param, tmp_path, pg) as url:
        yield url


@pytest.fixture
def db(empty_db_url: str) -> Iterator[Database]:
    upgrade(empty_db_url)
    database = Database(empty_db_url)
    try:
        yield database
    finally:
        database.dispose()
