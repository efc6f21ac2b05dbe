"""Tick rows the database refuses for good, kept on disk instead of retried for ever.

The flusher writes every live trial's rows in one transaction and, while the database is down,
keeps them in memory and retries (lifecycle.py). That is right for an outage and wrong for a row
the database will never take (a value its JSON type refuses, a code bug): retried for ever, it
holds back every other trial's rows too, and all of them are lost when the process ends. So a
failed batch is split per trial; a trial whose own rows are refused for a data error has them
appended to `<data_dir>/quarantine/<trial_id>.jsonl` (one JSON object a row, with the error,
written so that any value survives: repr for what JSON cannot hold) and logged as an error, and
the other trials' rows are written as usual.
"""

from __future__ import annotations

import json
import logging
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import orjson
from sqlalchemy.exc import DBAPIError, DisconnectionError, InterfaceError, OperationalError, StatementError
from sqlalchemy.exc import TimeoutError as PoolTimeout

from steakhouse.store.types import utcnow

log = logging.getLogger(__name__)

_TRANSIENT = (OperationalError, InterfaceError, DisconnectionError, PoolTimeout, OSError, ConnectionError)


def is_data_error(exc: BaseException) -> bool:
    """Whether retrying the same rows can never succeed (the rows are at fault, not the link)."""
    if isinstance(exc, _TRANSIENT):
        return False
    if isinstance(exc, DBAPIError) and exc.connection_invalidated:
        return False
    # DataError/ProgrammingError from the driver, or a value the column type cannot encode
    # (StatementError wrapping TypeError/ValueError).
    return isinstance(exc, (StatementError, TypeError, ValueError))


def _plain(value: Any) -> Any:
    """What json.dumps cannot write: a payload encoded at its tick (json_text.fragment) as its
    JSON, anything else as its repr."""
    if isinstance(value, orjson.Fragment):
        return orjson.loads(orjson.dumps(value))
    return repr(value)


class Quarantine:
    """The folder of refused rows, and how many rows went there in this process."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.rows = 0
        self._lock = threading.Lock()  # writes come from asyncio.to_thread workers

    def keep(self, trial_id: str, rows: Sequence[dict[str, Any]], *, lease_epoch: int, error: BaseException) -> Path:
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / f"{trial_id}.jsonl"
        reason = f"{type(error).__name__}: {error}"[:2000]
        at = utcnow().isoformat()
        lines = [
            json.dumps(
                {"trial_id": trial_id, "lease_epoch": lease_epoch, "quarantined_at": at, "error": reason, "row": row},
                default=_plain,
                allow_nan=True,
            )
            for row in rows
        ]
        with self._lock, path.open("a", encoding="utf-8") as fh:
            for line in lines:
                fh.write(line + "\n")
            fh.flush()
        self.rows += len(rows)
        ticks = [r.get("tick") for r in rows]
        log.error(
            "trial %s: the database refused %d tick rows (ticks %s-%s) for good (%s); kept in %s",
            trial_id,
            len(rows),
            ticks[0] if ticks else "-",
            ticks[-1] if ticks else "-",
            reason[:300],
            path,
        )
        return path
