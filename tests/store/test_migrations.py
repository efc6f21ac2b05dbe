"""Alembic: upgrade head builds the schema the models describe; downgrade base removes it."""

from __future__ import annotations

import sqlalchemy as sa
from steakhouse.store.db import make_engine
from steakhouse.store.migrate import downgrade, upgrade
from steakhouse.store.models import Base

TABLES = set(Base.metadata.tables)


def table_names(url: str) -> set[str]:
    engine = make_engine(url)
    try:
        return set(sa.inspect(engine).get_table_names())
    finally:
        engine.dispose()


def test_upgrade_then_downgrade_to_base_and_back(empty_db_url: str) -> None:
    upgrade(empty_db_url)
    assert table_names(empty_db_url) == TABLES | {"alembic_version"}
    downgrade(empty_db_url, revision="base")
    assert table_names(empty_db_url) <= {"alembic_version"}
    upgrade(empty_db_url)
    assert table_names(empty_db_url) == TABLES | {"alembic_version"}


def test_migrated_schema_matches_the_models(empty_db_url: str) -> None:
    """No drift: autogenerate finds nothing to add or drop after `upgrade head`."""
    from alembic.autogenerate import compare_metadata
    from alembic.migration import MigrationContext

    upgrade(empty_db_url)
    engine = make_engine(empty_db_url)
    try:
        with engine.connect() as conn:
            diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    finally:
        engine.dispose()
    assert diff == []


def test_upgrade_is_idempotent(empty_db_url: str) -> None:
    upgrade(empty_db_url)
    upgrade(empty_db_url)
    assert "trials" in table_names(empty_db_url)
