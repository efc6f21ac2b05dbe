"""This server instance's name, and the one-instance rule of SQLite.

Several instances may share one PostgreSQL (store/leases.py decides which runs each live trial).
SQLite has one writer and no row locks: a second `steakhouse serve` on the same file is refused
(an exclusive lock on `<database>.instance.lock`, released by the OS when the process ends,
however it ends).
"""

from __future__ import annotations

import fcntl
import os
import socket
from pathlib import Path
from typing import IO

from sqlalchemy.engine import make_url


class InstanceConflict(RuntimeError):
    pass


def default_instance_id(port: int) -> str:
    """host:port, stable across restarts (a restarted instance takes its trials back at once);
    with a random port (0), host-pid."""
    host = socket.gethostname()
    return f"{host}:{port}" if port else f"{host}-{os.getpid()}"


def is_sqlite(url: str) -> bool:
    return make_url(url).get_backend_name() == "sqlite"


def claim_sqlite(url: str) -> IO[str] | None:
    """Hold the SQLite file's instance lock for this process (keep the returned file open);
    None for other databases. Raises InstanceConflict when another instance holds it."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite" or not parsed.database or parsed.database == ":memory:":
        return None
    path = Path(parsed.database).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    handle = open(path.with_name(path.name + ".instance.lock"), "a+", encoding="utf-8")  # noqa: SIM115 - held
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "another process"
        handle.close()
        raise InstanceConflict(
            f"another steakhouse serve ({holder}) is already using the SQLite database {path}. "
            "SQLite allows one instance; to run several, use PostgreSQL (--database-url postgresql+psycopg://…)."
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"pid {os.getpid()}\n")
    handle.flush()
    return handle
