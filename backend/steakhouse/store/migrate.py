"""Run the Alembic migrations from code, whatever the working directory."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config

DEFAULT_MIGRATIONS_DIR = Path(__file__).resolve().parents[3] / "migrations"


def alembic_config(url: str, migrations_dir: Path | None = None) -> Config:
    directory = migrations_dir or DEFAULT_MIGRATIONS_DIR
    if not (directory / "env.py").is_file():
        raise FileNotFoundError(f"no Alembic migrations at {directory} (set STEAKHOUSE_MIGRATIONS_DIR)")
    config = Config()
    config.set_main_option("script_location", str(directory))
    config.set_main_option("path_separator", "os")
    config.attributes["database_url"] = url
    return config


def upgrade(url: str, *, migrations_dir: Path | None = None, revision: str = "head") -> None:
    command.upgrade(alembic_config(url, migrations_dir), revision)


def downgrade(url: str, *, migrations_dir: Path | None = None, revision: str = "base") -> None:
    command.downgrade(alembic_config(url, migrations_dir), revision)
