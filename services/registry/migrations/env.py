"""Alembic environment: migrate the connection :mod:`services.registry.migrate` passes in.

``config.attributes["connection"]`` is an open connection (the caller holds the migration
lock); without one, an engine is made from ``sqlalchemy.url`` (for ``alembic`` on the command
line, e.g. autogenerate against a scratch SQLite file). SQLite gets batch mode, so that later
revisions can alter tables.
"""

from __future__ import annotations

from alembic import context
from sqlalchemy import Connection

import cprim.services.registry.primitives  # noqa: F401 - registers the registry's tables
from cprim.services.registry.database import make_engine
from cprim.services.registry.models import Base

target_metadata = Base.metadata


def _run(connection: Connection) -> None:
    context.configure(
        connection=connection,
        target_metadata=target_metadata,
        render_as_batch=connection.dialect.name == "sqlite",
        compare_type=True,
    )
    with context.begin_transaction():
        context.run_migrations()


def _run_online() -> None:
    connection = context.config.attributes.get("connection")
    if connection is not None:
        _run(connection)
        return
    url = context.config.get_main_option("sqlalchemy.url")
    if not url:
        raise RuntimeError("alembic: set sqlalchemy.url or pass a connection")
    engine = make_engine(url)
    try:
        with engine.connect() as connection:
            _run(connection)
            connection.commit()
    finally:
        engine.dispose()


_run_online()
