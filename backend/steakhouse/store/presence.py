"""An instance's presence in PostgreSQL: a session-level advisory lock on its name, held on a
connection of its own for as long as the process lives.

PostgreSQL drops the lock the moment that connection ends, and when a process is killed the
kernel closes its sockets at once, so the database knows within milliseconds that a lease's
owner is dead, while a frozen process (SIGSTOP, a long pause) still holds its connection and
its lock. store/leases.py takes a live-looking lease at once when its owner is absent, instead
of waiting out the lease (3 s after kill -9 before); a frozen owner's lease is still only taken
once it expires, and the epoch fences every write either way.

The lock key is a hash of the instance name. A collision or a second process with the same
name only makes an owner look present (the lease is then taken on expiry, as before); an owner
whose presence connection broke looks absent and may lose a trial early: its next write is
refused by the epoch and it drops the trial, as when it was frozen. SQLite has one instance:
no presence.
"""

from __future__ import annotations

import hashlib
import logging
import threading

from sqlalchemy import Connection, Engine, text
from sqlalchemy.orm import Session

log = logging.getLogger(__name__)

_PRESENT = text(
    "SELECT EXISTS (SELECT 1 FROM pg_locks WHERE locktype = 'advisory' AND granted AND objsubid = 1"
    " AND database = (SELECT oid FROM pg_database WHERE datname = current_database())"
    " AND classid = CAST(CAST(:hi AS bigint) AS oid) AND objid = CAST(CAST(:lo AS bigint) AS oid))"
)


def presence_key(owner: str) -> int:
    """The advisory lock key of an instance name: 63 bits of its SHA-256 (never negative)."""
    digest = hashlib.sha256(b"steakhouse-instance\0" + owner.encode()).digest()
    return int.from_bytes(digest[:8], "big") & 0x7FFF_FFFF_FFFF_FFFF


def owner_present(session: Session, owner: str) -> bool:
    """Whether the instance `owner` holds its presence lock now (always True off PostgreSQL)."""
    if session.get_bind().dialect.name != "postgresql":
        return True
    key = presence_key(owner)
    return bool(session.scalar(_PRESENT, {"hi": key >> 32, "lo": key & 0xFFFF_FFFF}))


class Presence:
    """This instance's presence lock (PostgreSQL only): `hold()` at start, `keep()` now and then
    (takes it again after its connection broke), `release()` at the end. Thread-safe."""

    def __init__(self, engine: Engine, owner: str) -> None:
        self.engine, self.owner, self.key = engine, owner, presence_key(owner)
        self.enabled = engine.dialect.name == "postgresql"
        self._conn: Connection | None = None
        self._lock = threading.Lock()
        self.held = False

    def hold(self) -> bool:
        """Take the lock on a connection of its own; False when another session holds it."""
        if not self.enabled:
            return False
        with self._lock:
            self._close()
            conn = self.engine.connect()
            conn.detach()  # out of the pool: closing it ends the session (and the lock)
            held = bool(conn.scalar(text("SELECT pg_try_advisory_lock(:k)"), {"k": self.key}))
            conn.commit()  # a session-level lock outlives the transaction
            if not held:
                log.warning("instance %s: its presence lock is held by another session (same name?)", self.owner)
                conn.close()
                return False
            self._conn, self.held = conn, True
            return True

    def keep(self) -> None:
        """Check the lock's connection; take the lock again when it was lost (database restart,
        network). Raises when the database is unreachable (the caller retries later)."""
        if not self.enabled:
            return
        with self._lock:
            conn = self._conn
            if conn is not None:
                try:
                    conn.scalar(text("SELECT 1"))
                    conn.commit()
                    return
                except Exception:
                    log.warning("instance %s: presence connection lost; taking the lock again", self.owner)
        self.hold()

    def release(self) -> None:
        with self._lock:
            self._close()

    def _close(self) -> None:
        conn, self._conn, self.held = self._conn, None, False
        if conn is not None:
            try:
                conn.close()  # the session ends: PostgreSQL drops its locks
            except Exception as exc:
                log.debug("closing the presence connection: %s", exc)
