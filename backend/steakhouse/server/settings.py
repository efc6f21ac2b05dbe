"""The one settings object: environment variables `STEAKHOUSE_*`, overridden by CLI flags.

STEAKHOUSE_DATABASE_URL   SQLAlchemy URL; default SQLite at <data dir>/steakhouse.db
STEAKHOUSE_DATA_DIR       data folder (default ./data)
STEAKHOUSE_ADMIN_TOKEN    admin bearer token; unset: one is generated at first start
STEAKHOUSE_STUDIES_DIR    study configs loaded at startup, instead of the shipped studies (repo.py)
STEAKHOUSE_LAYOUTS_DIR    a lab's own layouts, added to the shipped ones (repo.layout_dirs)
STEAKHOUSE_FRONTEND_DIR   browser pages served at /static (default: the shipped frontend)
STEAKHOUSE_MIGRATIONS_DIR Alembic scripts (default: the shipped migrations)
STEAKHOUSE_TICK_HZ        overrides every study's tick rate (demos, bots, tests)
STEAKHOUSE_INSTANCE_ID    this instance's name among several on one PostgreSQL (default host:port)
STEAKHOUSE_BODY_LIMIT_BYTES    request body limit of every route but the study upload (16 KiB)
STEAKHOUSE_UPLOAD_LIMIT_BYTES  body limit of PUT /api/admin/studies/{slug} (1 MiB)
STEAKHOUSE_HEADER_LIMIT_BYTES  request line + headers, larger is refused with 400 (16 KiB)
STEAKHOUSE_ENTRY_RATE_PER_S    entries per second per client address, refilled (5; 0 = no limit)
STEAKHOUSE_ENTRY_BURST         entries one address may make at once (300)
STEAKHOUSE_FORWARDED_ALLOW_IPS proxies whose X-Forwarded-For / -Proto are believed: comma-separated
                               addresses or networks, "*" for any (default none: the peer's address)
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field, SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict

from steakhouse.repo import FRONTEND_DIR, MIGRATIONS_DIR, STUDIES_DIR
from steakhouse.store.db import sqlite_url_for


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="STEAKHOUSE_", extra="ignore")

    data_dir: Path = Path("data")
    database_url: str | None = None
    admin_token: SecretStr | None = None
    studies_dir: Path = STUDIES_DIR
    layouts_dir: Path | None = None  # added to the shipped layouts
    frontend_dir: Path = FRONTEND_DIR
    migrations_dir: Path = MIGRATIONS_DIR
    tick_hz: float | None = Field(default=None, gt=0, le=60)
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    instance_id: str | None = Field(default=None, min_length=1, max_length=128)
    # Request limits (server/limits.py, server/ratelimit.py); every one is checked before parsing.
    body_limit_bytes: int = Field(default=16 * 1024, ge=1024)
    upload_limit_bytes: int = Field(default=1024 * 1024, ge=1024)
    header_limit_bytes: int = Field(default=16 * 1024, ge=4096)
    entry_rate_per_s: float = Field(default=5.0, ge=0)
    entry_burst: int = Field(default=300, ge=1)
    # Empty: no proxy is trusted, the client address is the TCP peer's (uvicorn's own default
    # trusts 127.0.0.1, so any local process could name itself any address).
    forwarded_allow_ips: str = ""

    @property
    def resolved_database_url(self) -> str:
        return self.database_url or sqlite_url_for(self.data_dir)


@lru_cache
def get_settings() -> Settings:
    return Settings()
