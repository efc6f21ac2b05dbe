"""Filters on uvicorn's loggers: no secrets in log lines, no traceback floods from clients.

`install_log_filters()` (called by create_app, idempotent) adds both to `uvicorn.error` and
`uvicorn.access`.
"""

from __future__ import annotations

import logging
import re

_TOKEN = re.compile(r"(token=)[^&\s\"]+")


class RedactTokens(logging.Filter):
    """Replaces `token=<secret>` in log records with `token=***`.

    Websocket tokens travel in the query string (browsers cannot set headers on a websocket),
    so uvicorn's connection lines would otherwise log them.
    """

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.args, tuple) and any(isinstance(a, str) and "token=" in a for a in record.args):
            record.args = tuple(_TOKEN.sub(r"\1***", a) if isinstance(a, str) else a for a in record.args)
        elif isinstance(record.msg, str) and "token=" in record.msg:
            record.msg = _TOKEN.sub(r"\1***", record.msg)
        return True


class OneLineInvalidUtf8(logging.Filter):
    """uvicorn logs a text frame with invalid UTF-8 with a full traceback (`logger.exception`),
    so any client could flood the log; it is the client's fault and uvicorn already closed that
    socket with 1007. Keep one warning line, without the traceback."""

    PREFIX = "Invalid UTF-8 sequence received from client"

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.msg, str) and record.msg.startswith(self.PREFIX):
            record.msg = "websocket closed (1007): invalid UTF-8 in a text frame from the client"
            record.args = ()
            record.exc_info = None
            record.exc_text = None
            record.levelno, record.levelname = logging.WARNING, "WARNING"
        return True


def install_log_filters() -> None:
    for name in ("uvicorn.error", "uvicorn.access"):
        logger = logging.getLogger(name)
        for kind in (RedactTokens, OneLineInvalidUtf8):
            if not any(isinstance(f, kind) for f in logger.filters):
                logger.addFilter(kind())
