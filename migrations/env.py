"""Alembic environment: metadata from the models, the URL from settings.

The server calls this through `steakhouse.store.migrate`, which passes the URL in
`config.attributes["database_url"]`; run by hand, the URL comes from `Settings`
(STEAKHOUSE_DATABASE_URL, else the SQLite file in the data folder).
"""

from __future__ import annotations

from logging.config import fileConfig

from alembic import context
from steakhouse.server.settings import Settings
from steakhouse.store.db import make_engine
from steakhouse.store.models import Base

config = context.config
target_metadata = Base.metadata

# Run by hand (`alembic upgrade head`): log as alembic.ini says. From the server: leave its logging.
if config.config_file_name and "database_url" not in config.attributes:
    fileConfig(config.config_file_name, disable_existing_loggers=False)


def database_url() -> str:
    return config.attributes.get("database_url") or Settings().resolved_database_url


def run_migrations_offline() -> None:
    context.configure(
        url=database_url(),
        target_metadata=target_metadata,
        literal_binds=True,
        render_as_batch=True,
    )
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    engine = make_engine(database_url())
    try:
        with engine.connect() as connection:
            # Batch mode lets later migrations alter SQLite tables (copy-and-move).
            context.configure(connection=connection, target_metadata=target_metadata, render_as_batch=True)
            with context.begin_transaction():
                context.run_migrations()
    finally:
        engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
