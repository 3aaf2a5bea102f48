"""The robots' hot path: ``name@alias`` / ``name`` + number -> version key, as cheap as it gets.

The lookups of :mod:`services.registry.versions` go through SQLAlchemy Core (a connection
context, statement cache, result processing): about 100 us a lookup on SQLite. Here the same
two statements are compiled once for the engine's dialect, and run on a pooled DBAPI
connection with a plain cursor: about 20 us. The query is the same single indexed join (the
unique indexes on ``primitives.name`` and ``aliases (primitive_id, alias)``, or
``versions (primitive_id, number)``).

A miss falls back to :mod:`services.registry.versions`, which says precisely what does not
exist; a driver error that means the database is out of reach becomes
:class:`~services.registry.errors.DatabaseUnavailableError`, as everywhere else.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import Select
from sqlalchemy.exc import DBAPIError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError

from cprim.services.registry.database import Database, aware
from cprim.services.registry.errors import DatabaseUnavailableError
from cprim.services.registry.versions import (
    ALIAS_QUERY,
    NUMBER_QUERY,
    VersionKey,
    resolve,
    version_key,
)


def _compile(statement: Select[Any], database: Database) -> tuple[str, tuple[str, ...] | None]:
    compiled = statement.compile(dialect=database.engine.dialect)
    order = tuple(compiled.positiontup) if compiled.positional and compiled.positiontup else None
    return str(compiled), order


def _moment(value: Any) -> datetime:
    # pysqlite hands back the stored text; psycopg an aware datetime.
    moment = datetime.fromisoformat(value) if isinstance(value, str) else value
    return aware(moment) or moment


class HotLookups:
    """Precompiled version lookups on one database (thread-safe: one pooled connection each)."""

    def __init__(self, database: Database) -> None:
        self._database = database
        self._by_alias = _compile(ALIAS_QUERY, database)
        self._by_number = _compile(NUMBER_QUERY, database)
        dbapi = database.engine.dialect.loaded_dbapi
        self._unavailable: tuple[type[BaseException], ...] = (
            dbapi.OperationalError,
            dbapi.InterfaceError,
        )

    def _fetch(self, query: tuple[str, tuple[str, ...] | None], values: dict[str, Any]) -> Any:
        sql, order = query
        params: Any = tuple(values[name] for name in order) if order else values
        try:
            connection = self._database.engine.raw_connection()
        except (DBAPIError, PoolTimeoutError) as exc:
            raise DatabaseUnavailableError(f"database unavailable: {exc}") from None
        try:
            cursor = connection.cursor()
            try:
                cursor.execute(sql, params)
                return cursor.fetchone()
            finally:
                cursor.close()
        except self._unavailable as exc:
            connection.invalidate()
            raise DatabaseUnavailableError(f"database unavailable: {exc}") from None
        finally:
            connection.close()

    def _key(self, row: Any, name: str) -> VersionKey:
        return VersionKey(
            id=int(row[0]),
            name=name,
            number=int(row[1]),
            etag=str(row[2]),
            created_at=_moment(row[3]),
            job_id=row[4],
        )

    def by_alias(self, name: str, alias: str) -> VersionKey:
        """The version ``name@alias`` names (:func:`services.registry.versions.resolve`)."""
        row = self._fetch(self._by_alias, {"name": name, "alias": alias})
        if row is None:
            return resolve(self._database, name, alias)  # raises RegistryNotFoundError, naming what
        return self._key(row, name)

    def by_number(self, name: str, number: int) -> VersionKey:
        """Version ``number`` of ``name`` (:func:`services.registry.versions.version_key`)."""
        row = self._fetch(self._by_number, {"name": name, "number": number})
        if row is None:
            return version_key(self._database, name, number)
        return self._key(row, name)


__all__ = ["HotLookups"]
