"""Run the Alembic migrations from code, whatever the working directory."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url
from sqlalchemy.pool import NullPool

from steakhouse.repo import MIGRATIONS_DIR


def alembic_config(url: str, migrations_dir: Path | None = None) -> Config:
    directory = migrations_dir or MIGRATIONS_DIR
    if not (directory / "env.py").is_file():
        raise FileNotFoundError(f"no Alembic migrations at {directory} (set STEAKHOUSE_MIGRATIONS_DIR)")
    config = Config()
    config.set_main_option("script_location", str(directory))
    config.set_main_option("path_separator", "os")
    config.attributes["database_url"] = url
    return config


# Instances that start together on one PostgreSQL (a cluster) migrate one after another.
_MIGRATION_LOCK = 0x5354454B  # an arbitrary constant key for pg_advisory_lock


def upgrade(url: str, *, migrations_dir: Path | None = None, revision: str = "head") -> None:
    if make_url(url).get_backend_name() != "postgresql":
        command.upgrade(alembic_config(url, migrations_dir), revision)
        return
    engine = create_engine(url, poolclass=NullPool)
    try:
        with engine.connect() as conn:
            conn.execute(text("SELECT pg_advisory_lock(:key)"), {"key": _MIGRATION_LOCK})
            try:
                command.upgrade(alembic_config(url, migrations_dir), revision)
            finally:
                conn.execute(text("SELECT pg_advisory_unlock(:key)"), {"key": _MIGRATION_LOCK})
    finally:
        engine.dispose()


def downgrade(url: str, *, migrations_dir: Path | None = None, revision: str = "base") -> None:
    command.downgrade(alembic_config(url, migrations_dir), revision)
