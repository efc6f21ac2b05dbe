"""Engine and session factory for SQLite (the default) and PostgreSQL.

SQLite gets WAL (readers do not block the writer), foreign keys on, and a long busy timeout so a
writer waits for the lock instead of failing; writes are serialised by SQLite itself. JSON columns
are written by json_text (orjson): the game loop stores a tick row per trial five times a second.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker

from steakhouse import json_text

SQLITE_BUSY_TIMEOUT_S = 30.0


def sqlite_url_for(data_dir: Path) -> str:
    return f"sqlite:///{(data_dir / 'steakhouse.db').resolve()}"


def make_engine(url: str) -> Engine:
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        if parsed.database and parsed.database != ":memory:":
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(
            url,
            connect_args={"timeout": SQLITE_BUSY_TIMEOUT_S, "check_same_thread": False},
            json_serializer=json_text.dumps,
        )
        event.listen(engine, "connect", _sqlite_pragmas)
        return engine
    # The request threadpool and the game loop share this pool; keep headroom for bursts.
    return create_engine(url, pool_size=10, max_overflow=30, pool_pre_ping=True, json_serializer=json_text.dumps)


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute(f"PRAGMA busy_timeout={int(SQLITE_BUSY_TIMEOUT_S * 1000)}")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.close()


class Database:
    """One engine and its session factory; the app keeps one on `app.state.db`."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.engine = make_engine(url)
        self.sessionmaker = sessionmaker(self.engine, expire_on_commit=False)

    @contextmanager
    def session(self) -> Iterator[Session]:
        """A session for one unit of work outside a request (the game loop, startup)."""
        with self.sessionmaker() as session:
            yield session

    def dispose(self) -> None:
        self.engine.dispose()
