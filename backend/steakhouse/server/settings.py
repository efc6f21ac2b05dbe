"""The one settings object: environment variables `STEAKHOUSE_*`, overridden by CLI flags.

STEAKHOUSE_DATABASE_URL   SQLAlchemy URL; default SQLite at <data dir>/steakhouse.db
STEAKHOUSE_DATA_DIR       data folder (default ./data)
STEAKHOUSE_ADMIN_TOKEN    admin bearer token; unset: one is generated at first start
STEAKHOUSE_STUDIES_DIR    study configs loaded at startup (default: the repo's studies/)
STEAKHOUSE_LAYOUTS_DIR    layouts (default: the repo's layouts/)
STEAKHOUSE_FRONTEND_DIR   browser pages served at /static (default: the repo's frontend/)
STEAKHOUSE_MIGRATIONS_DIR Alembic scripts (default: the repo's migrations/)
STEAKHOUSE_TICK_HZ        overrides every study's tick rate (demos, bots, tests)
STEAKHOUSE_INSTANCE_ID    this instance's name among several on one PostgreSQL (default host:port)
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field, SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict

from steakhouse.repo import FRONTEND_DIR, LAYOUTS_DIR, MIGRATIONS_DIR, STUDIES_DIR
from steakhouse.store.db import sqlite_url_for


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="STEAKHOUSE_", extra="ignore")

    data_dir: Path = Path("data")
    database_url: str | None = None
    admin_token: SecretStr | None = None
    studies_dir: Path = STUDIES_DIR
    layouts_dir: Path = LAYOUTS_DIR
    frontend_dir: Path = FRONTEND_DIR
    migrations_dir: Path = MIGRATIONS_DIR
    tick_hz: float | None = Field(default=None, gt=0, le=60)
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    instance_id: str | None = Field(default=None, min_length=1, max_length=128)

    @property
    def resolved_database_url(self) -> str:
        return self.database_url or sqlite_url_for(self.data_dir)


@lru_cache
def get_settings() -> Settings:
    return Settings()
