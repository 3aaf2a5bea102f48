"""Bring a database to the newest schema (``alembic upgrade head``), safely from many processes.

The API, the workers and ``cprim token`` all call :func:`upgrade` at start-up. Several of them
may start at once, so the upgrade runs under a lock: on PostgreSQL a transaction-scoped
advisory lock (the DDL is transactional, so a migration is all or nothing); on SQLite an
exclusive ``flock`` on ``<database>.migrate.lock``.

A database made by :class:`~services.registry.catalog.Catalog` before any migration ran (its
``create_all`` makes ``logs`` and ``teach_events``) is adopted: the initial revision creates
those two tables only if they are missing.

The environment is ``services/registry/migrations`` (``env.py``, ``versions/``). To write a
new revision, autogenerate it against a scratch SQLite file that is at ``head``::

    python -m cprim.services.registry.migrate revision "what changed" --url sqlite:////tmp/x.sqlite

and review it by hand.
"""

from __future__ import annotations

import fcntl
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import text

from cprim.services.registry.database import (
    SCHEMA_LOCK_KEY,
    UNAVAILABLE,
    Database,
    describe,
    is_unavailable,
)
from cprim.services.registry.errors import DatabaseUnavailableError

#: The Alembic environment.
MIGRATIONS_DIR = Path(__file__).resolve().parent / "migrations"


def alembic_config(url: str | None = None) -> Config:
    """An Alembic configuration for the registry's environment (``url`` for the CLI only)."""
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS_DIR))
    if url is not None:
        config.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    return config


def head_revision() -> str:
    """The newest revision of the environment."""
    head = ScriptDirectory.from_config(alembic_config()).get_current_head()
    if head is None:  # pragma: no cover - the package ships its revisions
        raise RuntimeError(f"no revisions in {MIGRATIONS_DIR}")
    return head


@contextmanager
def _file_lock(database: Database) -> Iterator[None]:
    path = database.engine.url.database
    if not database.is_sqlite or not path or path == ":memory:":
        yield
        return
    lock_path = Path(f"{path}.migrate.lock")
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    with lock_path.open("a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def upgrade(database: Database, revision: str = "head") -> None:
    """Migrate ``database`` to ``revision`` (``head`` by default), under the lock.

    Raises
    ------
    DatabaseUnavailableError
        If the database cannot be reached.
    """
    config = alembic_config()
    try:
        with _file_lock(database), database.engine.connect() as connection:
            if not database.is_sqlite:
                connection.execute(
                    text("SELECT pg_advisory_xact_lock(:key)"), {"key": SCHEMA_LOCK_KEY}
                )
            config.attributes["connection"] = connection
            command.upgrade(config, revision)
            connection.commit()
    except UNAVAILABLE as exc:
        if not is_unavailable(exc):
            raise
        raise DatabaseUnavailableError(f"database unavailable: {describe(exc)}") from None


def current_revision(database: Database) -> str | None:
    """The revision ``database`` is at (``None`` before the first migration).

    Raises
    ------
    DatabaseUnavailableError
        If the database cannot be reached.
    """
    with database.read() as connection:
        return MigrationContext.configure(connection).get_current_revision()


def _main(argv: list[str]) -> int:
    """``python -m cprim.services.registry.migrate revision MESSAGE --url URL`` (autogenerate)."""
    if len(argv) != 4 or argv[0] != "revision" or argv[2] != "--url":
        print(__doc__, file=sys.stderr)
        return 2
    message, url = argv[1], argv[3]
    database = Database(url)
    try:
        upgrade(database)
    finally:
        database.close()
    command.revision(alembic_config(url), message=message, autogenerate=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(_main(sys.argv[1:]))
