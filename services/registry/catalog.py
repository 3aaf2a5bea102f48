"""The catalog of recorded logs: the API the ingest, the import command and the REST API use.

>>> catalog = Catalog("sqlite:///data/catalog.sqlite")   # or Catalog.for_data_dir(dir)
>>> log = catalog.register(robot="robot_7", path="/data/robot_7/a.mcap")
>>> catalog.update(log.id, status="closed", end_ns=..., message_counts={...})
>>> catalog.add_teach_events(log.id, [TeachEvent(t_ns=..., event="start", label="funnel")])
>>> catalog.list(robot="robot_7", status="closed"); catalog.teach_events(log.id)

Paths are stored absolute (made so on the way in: a relative one is taken from the current
working directory), so that a worker started elsewhere finds the files.

Every method opens its own short transaction, so one ``Catalog`` may be shared by threads.
Results are plain frozen dataclasses (:class:`LogRecord`, :class:`TeachEvent`), never ORM
objects. SQLite (the default, WAL journal, 5 s busy timeout) and PostgreSQL
(``postgresql://...``, needs the ``psycopg`` driver) work alike. Every database failure is a
:class:`~services.registry.errors.CatalogError` with a one-line message.
"""

from __future__ import annotations

import builtins
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import delete, select, text
from sqlalchemy.engine import Engine
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session, sessionmaker

from cprim.services.errors import ConfigError
from cprim.services.registry.database import SCHEMA_LOCK_KEY, describe, is_disk_full, make_engine
from cprim.services.registry.errors import CatalogError, LogNotFoundError, StorageFullError
from cprim.services.registry.models import LOG_STATUSES, TEACH_EVENTS, Base, LogRow, TeachEventRow

_UPDATABLE = frozenset(
    {"path", "status", "start_ns", "end_ns", "topics", "message_counts", "sha256", "size_bytes"}
)


@dataclass(frozen=True)
class TeachEvent:
    """A teach event of a log: ``t_ns`` (header stamp, ns), ``event``, ``label``."""

    t_ns: int
    event: str
    label: str = ""


@dataclass(frozen=True)
class LogRecord:
    """One catalogued log file (a row of ``logs``).

    ``topics`` maps MCAP topic -> ROS type, ``message_counts`` MCAP topic -> messages;
    ``start_ns``/``end_ns`` are the first/last log times (receive times, ns since the
    epoch); ``status`` is one of ``recording``, ``closed``, ``recovered``, ``failed``.
    """

    id: str
    robot: str
    path: str
    status: str
    created_at: datetime
    start_ns: int | None = None
    end_ns: int | None = None
    topics: dict[str, str] = field(default_factory=dict)
    message_counts: dict[str, int] = field(default_factory=dict)
    sha256: str | None = None
    size_bytes: int | None = None


def _record(row: LogRow) -> LogRecord:
    created_at = row.created_at
    if created_at.tzinfo is None:  # SQLite keeps no zone; the value was written as UTC
        created_at = created_at.replace(tzinfo=UTC)
    return LogRecord(
        id=row.id,
        robot=row.robot,
        path=row.path,
        status=row.status,
        created_at=created_at,
        start_ns=row.start_ns,
        end_ns=row.end_ns,
        topics=dict(row.topics or {}),
        message_counts={key: int(value) for key, value in (row.message_counts or {}).items()},
        sha256=row.sha256,
        size_bytes=row.size_bytes,
    )


def _make_engine(url: str) -> Engine:
    # The registry's engine (URL normalisation, SQLite pragmas, pool), catalog errors.
    try:
        return make_engine(url)
    except ConfigError as exc:
        raise CatalogError(f"catalog: {exc}") from None


class Catalog:
    """The catalog of logs on one database.

    Parameters
    ----------
    url
        SQLAlchemy URL: ``sqlite:///path/catalog.sqlite`` or ``postgresql://host/db``.
    create
        Create missing tables (the default).

    Raises
    ------
    CatalogError
        If the database cannot be reached or its driver is missing.
    """

    def __init__(self, url: str, *, create: bool = True) -> None:
        self.url = url
        self._engine = _make_engine(url)
        self._sessions = sessionmaker(self._engine, expire_on_commit=False)
        if create:
            try:
                self._create_tables()
            except SQLAlchemyError as exc:
                self._engine.dispose()
                message = " ".join(str(exc.orig if hasattr(exc, "orig") else exc).split())
                raise CatalogError(f"catalog {url}: {message}") from None

    def _create_tables(self) -> None:
        # On PostgreSQL two services starting on a new database (an ingest and the API)
        # would both create `logs`, and one fail on the type's unique index: the schema
        # lock (the migrations' too) makes them take turns. SQLite serialises writers.
        with self._engine.begin() as connection:
            if connection.dialect.name == "postgresql":
                connection.execute(
                    text("SELECT pg_advisory_xact_lock(:key)"), {"key": SCHEMA_LOCK_KEY}
                )
            Base.metadata.create_all(connection)

    @classmethod
    def for_data_dir(cls, data_dir: Path, url: str | None = None) -> Catalog:
        """The catalog at ``url``, or the SQLite file ``<data_dir>/catalog.sqlite``."""
        return cls(url or f"sqlite:///{Path(data_dir) / 'catalog.sqlite'}")

    def close(self) -> None:
        """Release the database connections."""
        self._engine.dispose()

    def __enter__(self) -> Catalog:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    @contextmanager
    def _session(self) -> Iterator[Session]:
        session = self._sessions()
        try:
            yield session
            session.commit()
        except CatalogError:
            session.rollback()
            raise
        except SQLAlchemyError as exc:
            session.rollback()
            orig = getattr(exc, "orig", None) or exc
            if is_disk_full(exc):
                raise StorageFullError(f"catalog: the disk is full ({describe(exc)})") from None
            raise CatalogError(f"catalog: {' '.join(str(orig).split())}") from None
        finally:
            session.close()

    def register(
        self,
        *,
        robot: str,
        path: str | Path,
        status: str = "recording",
        log_id: str | None = None,
        **fields: Any,
    ) -> LogRecord:
        """Add a log; return its record. ``fields``: any of :meth:`update`'s.

        ``path`` is stored absolute (:func:`stored_path`).

        Raises
        ------
        CatalogError
            If the path is already registered or a field is unknown or invalid.
        """
        _check(status=status, **fields)
        row = LogRow(
            id=log_id or str(uuid.uuid4()),
            robot=robot,
            path=stored_path(path),
            status=status,
            topics=fields.pop("topics", None) or {},
            message_counts=fields.pop("message_counts", None) or {},
            **fields,
        )
        with self._session() as session:
            taken = session.scalars(select(LogRow.id).where(LogRow.path == row.path)).first()
            if taken is not None:
                raise CatalogError(f"catalog: {row.path} is already registered (log {taken})")
            session.add(row)
            session.flush()
            return _record(row)

    def update(self, log_id: str, **changes: Any) -> LogRecord:
        """Change fields of a log; return the new record.

        Fields: path, status, start_ns, end_ns, topics, message_counts, sha256, size_bytes.

        Raises
        ------
        LogNotFoundError
            If there is no such log.
        CatalogError
            If a field is unknown or a status invalid.
        """
        _check(**changes)
        if changes.get("path") is not None:
            changes["path"] = stored_path(changes["path"])
        with self._session() as session:
            row = session.get(LogRow, log_id)
            if row is None:
                raise LogNotFoundError(f"catalog: no log {log_id}")
            for name, value in changes.items():
                setattr(row, name, value)
            session.flush()
            return _record(row)

    def delete(self, log_id: str) -> None:
        """Remove a log and its teach events from the catalog (not its file); no-op if none."""
        with self._session() as session:
            session.execute(delete(TeachEventRow).where(TeachEventRow.log_id == log_id))
            session.execute(delete(LogRow).where(LogRow.id == log_id))

    def get(self, log_id: str) -> LogRecord:
        """The log ``log_id``. Raises :class:`LogNotFoundError` if there is none."""
        with self._session() as session:
            row = session.get(LogRow, log_id)
            if row is None:
                raise LogNotFoundError(f"catalog: no log {log_id}")
            return _record(row)

    def find_by_path(self, path: str | Path) -> LogRecord | None:
        """The log stored at ``path`` (relative: from the working directory), or ``None``."""
        with self._session() as session:
            query = select(LogRow).where(LogRow.path.in_({str(path), stored_path(path)}))
            row = session.scalars(query).first()
            return None if row is None else _record(row)

    def find_by_sha256(self, sha256: str, *, robot: str | None = None) -> LogRecord | None:
        """The oldest log whose file has this SHA-256 (of one robot if given), or ``None``."""
        query = select(LogRow).where(LogRow.sha256 == sha256)
        if robot is not None:
            query = query.where(LogRow.robot == robot)
        with self._session() as session:
            row = session.scalars(query.order_by(LogRow.created_at, LogRow.id)).first()
            return None if row is None else _record(row)

    def list(
        self, *, robot: str | None = None, status: str | None = None, limit: int | None = None
    ) -> builtins.list[LogRecord]:
        """Logs, oldest first, optionally of one robot and/or one status."""
        query = select(LogRow).order_by(LogRow.created_at, LogRow.path)
        if robot is not None:
            query = query.where(LogRow.robot == robot)
        if status is not None:
            query = query.where(LogRow.status == status)
        if limit is not None:
            query = query.limit(limit)
        with self._session() as session:
            return [_record(row) for row in session.scalars(query)]

    def add_teach_events(self, log_id: str, events: Iterable[TeachEvent]) -> int:
        """Store teach events of a log; return how many.

        Raises
        ------
        LogNotFoundError
            If there is no such log.
        CatalogError
            If an event is not start, stop or discard.
        """
        rows = _event_rows(log_id, events)
        with self._session() as session:
            if session.get(LogRow, log_id) is None:
                raise LogNotFoundError(f"catalog: no log {log_id}")
            session.add_all(rows)
        return len(rows)

    def set_teach_events(self, log_id: str, events: Iterable[TeachEvent]) -> int:
        """Replace the teach events of a log (after recovery re-read them); return how many.

        Raises
        ------
        LogNotFoundError
            If there is no such log.
        CatalogError
            If an event is not start, stop or discard.
        """
        rows = _event_rows(log_id, events)
        with self._session() as session:
            if session.get(LogRow, log_id) is None:
                raise LogNotFoundError(f"catalog: no log {log_id}")
            session.execute(delete(TeachEventRow).where(TeachEventRow.log_id == log_id))
            session.add_all(rows)
        return len(rows)

    def teach_events(self, log_id: str) -> builtins.list[TeachEvent]:
        """The teach events of a log in time order (empty if none)."""
        query = (
            select(TeachEventRow)
            .where(TeachEventRow.log_id == log_id)
            .order_by(TeachEventRow.t_ns, TeachEventRow.id)
        )
        with self._session() as session:
            return [TeachEvent(row.t_ns, row.event, row.label) for row in session.scalars(query)]


def stored_path(path: str | Path) -> str:
    """``path`` as the catalog stores it: absolute, from the working directory if relative.

    Not resolved: a symbolic link in the data directory stays the path the writer chose.
    """
    return str(Path(path).expanduser().absolute())


def _event_rows(log_id: str, events: Iterable[TeachEvent]) -> list[TeachEventRow]:
    rows = []
    for item in events:
        if item.event not in TEACH_EVENTS:
            raise CatalogError(f"catalog: teach event {item.event!r} is not one of {TEACH_EVENTS}")
        rows.append(
            TeachEventRow(log_id=log_id, t_ns=item.t_ns, event=item.event, label=item.label)
        )
    return rows


def _check(**changes: Any) -> None:
    unknown = set(changes) - _UPDATABLE
    if unknown:
        raise CatalogError(f"catalog: unknown log field(s) {', '.join(sorted(unknown))}")
    status = changes.get("status")
    if status is not None and status not in LOG_STATUSES:
        raise CatalogError(f"catalog: status {status!r} is not one of {LOG_STATUSES}")
