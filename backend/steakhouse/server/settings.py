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

from steakhouse.store.db import sqlite_url_for

# backend/steakhouse/server/settings.py -> the repository (the package is installed editable).
REPO_ROOT = Path(__file__).resolve().parents[3]


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="STEAKHOUSE_", extra="ignore")

    data_dir: Path = Path("data")
    database_url: str | None = None
    admin_token: SecretStr | None = None
    studies_dir: Path = REPO_ROOT / "studies"
    layouts_dir: Path = REPO_ROOT / "layouts"
    frontend_dir: Path = REPO_ROOT / "frontend"
    migrations_dir: Path = REPO_ROOT / "migrations"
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
