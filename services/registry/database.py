"""One database for the registry: engine from a URL, SQLite pragmas, read and write transactions.

This module is the one engine factory: the catalog (:mod:`services.registry.catalog`), the
primitive registry, the worker and the API all build their engines with it.

- ``sqlite:///DIR/catalog.sqlite`` is the embedded default (:func:`default_url`): WAL
  journal, foreign keys on, a 5 s busy timeout. A write transaction starts with
  ``BEGIN IMMEDIATE`` so that SQLite's single writer is taken up front and a transaction never
  fails half-way with ``SQLITE_BUSY`` on upgrading a read lock.
- ``postgresql://...`` uses the psycopg 3 driver, a pre-ping pool and a connect timeout, so
  that a database that is down gives an error in seconds, never a hang.

Every "cannot reach the database" failure is a
:class:`~services.registry.errors.DatabaseUnavailableError` (the API answers it with 503 and
``Retry-After``).
"""

from __future__ import annotations

import errno
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import Connection, create_engine, event, text
from sqlalchemy.engine import Engine
from sqlalchemy.exc import DBAPIError, InterfaceError, OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError
from sqlalchemy.pool import StaticPool

from cprim.services.errors import ConfigError
from cprim.services.registry.errors import DatabaseUnavailableError, StorageFullError

#: File name of the embedded database under the data directory (shared with the catalog).
DATABASE_FILE = "catalog.sqlite"
#: SQLite waits this long for the writer lock before giving up, milliseconds.
SQLITE_BUSY_TIMEOUT_MS = 5000
#: PostgreSQL: give up connecting after this long, seconds.
POSTGRES_CONNECT_TIMEOUT_S = 5
#: Exceptions that mean the database cannot be reached (or is locked for too long).
UNAVAILABLE = (OperationalError, InterfaceError, PoolTimeoutError)


def default_url(data_dir: Path) -> str:
    """The embedded database of ``data_dir``: ``sqlite:///<data_dir>/catalog.sqlite``."""
    return f"sqlite:///{Path(data_dir) / DATABASE_FILE}"


def normalise_url(url: str) -> str:
    """``postgresql://`` and ``postgres://`` become ``postgresql+psycopg://`` (psycopg 3)."""
    if url.startswith(("postgresql://", "postgres://")):
        return "postgresql+psycopg://" + url.split("://", 1)[1]
    return url


#: Key of the PostgreSQL advisory lock held while the schema changes ("cprim" in ASCII): by
#: the migrations (:mod:`services.registry.migrate`) and by the catalog's ``create_all``, so
#: that services starting together on a new database never create a table twice.
SCHEMA_LOCK_KEY = 0x637072696D


def describe(exc: BaseException) -> str:
    """A one-line message for a database exception (the driver's, without SQL or params)."""
    orig = getattr(exc, "orig", None) or exc
    return " ".join(str(orig).split()) or type(orig).__name__


def aware(moment: datetime | None) -> datetime | None:
    """``moment`` as a timezone-aware UTC time (SQLite hands back naive UTC datetimes)."""
    if moment is None or moment.tzinfo is not None:
        return moment
    return moment.replace(tzinfo=UTC)


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.close()


def make_engine(url: str) -> Engine:
    """An engine for ``url`` with the pragmas or pool settings above.

    Raises
    ------
    ConfigError
        If the URL is malformed or names a database whose driver is not installed.
    """
    url = normalise_url(url)
    try:
        if url.startswith("sqlite"):
            memory = url in ("sqlite://", "sqlite:///:memory:")
            engine = create_engine(
                url,
                connect_args={"check_same_thread": False},
                poolclass=StaticPool if memory else None,
            )
            event.listen(engine, "connect", _sqlite_pragmas)
            return engine
        return create_engine(
            url,
            pool_pre_ping=True,
            pool_size=10,
            max_overflow=10,
            pool_timeout=10,
            connect_args={"connect_timeout": POSTGRES_CONNECT_TIMEOUT_S},
        )
    except ModuleNotFoundError as exc:
        raise ConfigError(f"database {url}: driver not installed ({exc.name})") from None
    except Exception as exc:  # noqa: BLE001 - SQLAlchemy raises ArgumentError, ValueError...
        raise ConfigError(f"database URL {url!r}: {describe(exc)}") from None


class Database:
    """An engine and its transactions: :meth:`read` and :meth:`write`, both Core connections.

    Parameters
    ----------
    url
        SQLAlchemy URL (``sqlite:///...`` or ``postgresql://...``).
    """

    def __init__(self, url: str) -> None:
        self.url = url
        self.engine = make_engine(url)
        self.dialect = self.engine.dialect.name

    @property
    def is_sqlite(self) -> bool:
        """Whether this is the embedded SQLite database."""
        return self.dialect == "sqlite"

    @classmethod
    def for_data_dir(cls, data_dir: Path, url: str | None = None) -> Database:
        """The database at ``url``, or the SQLite file of ``data_dir``."""
        return cls(url or default_url(data_dir))

    def close(self) -> None:
        """Release every pooled connection."""
        self.engine.dispose()

    @contextmanager
    def read(self) -> Iterator[Connection]:
        """A connection for reads, its transaction ended (a no-op commit) with the block.

        Raises
        ------
        DatabaseUnavailableError
            If the database cannot be reached.
        """
        with self._translated(), self.engine.connect() as connection:
            yield connection
            connection.commit()

    @contextmanager
    def write(self) -> Iterator[Connection]:
        """A write transaction: committed when the block ends, rolled back on an exception.

        SQLite takes the writer lock first (``BEGIN IMMEDIATE``).

        Raises
        ------
        DatabaseUnavailableError
            If the database cannot be reached or stays locked past the busy timeout.
        """
        with self._translated():
            if not self.is_sqlite:
                with self.engine.begin() as connection:
                    yield connection
                return
            with self.engine.connect() as raw:
                connection = raw.execution_options(isolation_level="AUTOCOMMIT")
                connection.exec_driver_sql("BEGIN IMMEDIATE")
                try:
                    yield connection
                except BaseException:
                    connection.exec_driver_sql("ROLLBACK")
                    raise
                connection.exec_driver_sql("COMMIT")

    def ping(self) -> bool:
        """Whether the database answers ``SELECT 1``."""
        try:
            with self.engine.connect() as connection:
                connection.execute(text("SELECT 1"))
        except (DBAPIError, PoolTimeoutError):
            return False
        return True

    @contextmanager
    def _translated(self) -> Iterator[None]:
        try:
            yield
        except UNAVAILABLE as exc:
            if is_disk_full(exc):
                raise StorageFullError(f"the database's disk is full: {describe(exc)}") from None
            if isinstance(exc, DBAPIError) and not _is_unavailable(exc):
                raise
            raise DatabaseUnavailableError(f"database unavailable: {describe(exc)}") from None


#: What SQLite, PostgreSQL and the OS say when a disk is full.
_DISK_FULL = ("database or disk is full", "no space left on device", "disk quota exceeded")


def is_disk_full(exc: BaseException) -> bool:
    """Whether ``exc`` (a database or OS error) says the disk is full."""
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    if getattr(getattr(exc, "orig", None), "sqlstate", None) == "53100":  # PostgreSQL disk_full
        return True
    return any(text in describe(exc).lower() for text in _DISK_FULL)


def is_unavailable(exc: BaseException) -> bool:
    """Whether a database exception means "out of reach" (rather than a bad statement)."""
    if isinstance(exc, PoolTimeoutError):
        return True
    return isinstance(exc, OperationalError | InterfaceError) and _is_unavailable(exc)


def _is_unavailable(exc: DBAPIError) -> bool:
    # OperationalError also covers SQL errors on SQLite ("no such table"); those are bugs or
    # a database without migrations, not an outage, and must stay visible.
    message = describe(exc).lower()
    return not any(text in message for text in ("no such table", "no such column", "syntax error"))


__all__ = [
    "DATABASE_FILE",
    "SCHEMA_LOCK_KEY",
    "UNAVAILABLE",
    "Database",
    "aware",
    "default_url",
    "describe",
    "is_disk_full",
    "is_unavailable",
    "make_engine",
    "normalise_url",
]
