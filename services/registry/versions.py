"""Reading primitives and their versions, moving aliases, and recording executions.

Versions are written only by :func:`services.registry.jobs.complete_job`. Here they are read:
:func:`resolve` is the robots' hot path (``name@alias`` or ``name`` + number -> the version's
id and ETag, one query over unique indexes); :func:`version_body` loads the immutable body,
which callers may cache for ever by version id.
"""

from __future__ import annotations

import re
import uuid
from dataclasses import dataclass
from datetime import datetime
from typing import Any, cast

from sqlalchemy import Connection, Table, bindparam, case, delete, func, select
from sqlalchemy.dialects.postgresql import insert as postgres_insert
from sqlalchemy.dialects.sqlite import insert as sqlite_insert

from cprim.services.registry.database import Database, aware
from cprim.services.registry.errors import RegistryConflictError, RegistryNotFoundError
from cprim.services.registry.models import utc_now
from cprim.services.registry.primitives import (
    LATEST,
    AliasRow,
    ExecutionRow,
    PrimitiveRow,
    VersionRow,
)

_P = cast("Table", PrimitiveRow.__table__)
_V = cast("Table", VersionRow.__table__)
_A = cast("Table", AliasRow.__table__)
_E = cast("Table", ExecutionRow.__table__)

_KEY_COLUMNS = (_V.c.id, _V.c.number, _V.c.etag, _V.c.created_at, _V.c.job_id)
#: name@alias -> version: one query, over the unique indexes of primitives and aliases.
ALIAS_QUERY = (
    select(*_KEY_COLUMNS)
    .select_from(_P.join(_A, _A.c.primitive_id == _P.c.id).join(_V, _V.c.id == _A.c.version_id))
    .where(_P.c.name == bindparam("name"), _A.c.alias == bindparam("alias"))
)
#: name + number -> version: one query, over the unique (primitive_id, number) index.
NUMBER_QUERY = (
    select(*_KEY_COLUMNS)
    .select_from(_P.join(_V, _V.c.primitive_id == _P.c.id))
    .where(_P.c.name == bindparam("name"), _V.c.number == bindparam("number"))
)


@dataclass(frozen=True)
class VersionKey:
    """What identifies a version and its body: enough to answer a conditional GET."""

    id: int
    name: str
    number: int
    etag: str
    created_at: datetime
    job_id: str | None


@dataclass(frozen=True)
class VersionMeta:
    """A version's metadata (everything but the body and the figure)."""

    number: int
    created_at: datetime
    job_id: str | None
    etag: str
    n_compliant_axes: int
    sources: list[dict[str, Any]]
    params: dict[str, Any]
    package_version: str
    has_figure: bool
    aliases: list[str]
    runs: int = 0
    successes: int = 0
    last_run_at: datetime | None = None
    schema_version: str | None = None


def body_schema_version(head: str | None) -> str | None:
    """The ``schema_version`` a stored body opens with (``"1"``, ``"2"``), or None.

    Every body the worker writes is a record dumped with ``schema_version`` first
    (``{"schema_version":"2",...``): its first characters say the version without reading
    the whole body (:data:`SCHEMA_HEAD_CHARS` of them are selected).
    """
    match = _SCHEMA_HEAD.match(head or "")
    return match["version"] if match else None


#: How many leading characters of a body :func:`body_schema_version` reads.
SCHEMA_HEAD_CHARS = 40
_SCHEMA_HEAD = re.compile(r'^\{\s*"schema_version"\s*:\s*"(?P<version>[0-9]+(?:\.[0-9]+)?)"')


@dataclass(frozen=True)
class PrimitiveInfo:
    """A primitive: its versions (oldest first) and aliases (alias -> version number)."""

    name: str
    created_at: datetime
    aliases: dict[str, int]
    versions: list[VersionMeta]


@dataclass(frozen=True)
class PrimitiveSummary:
    """One line of the primitive list."""

    name: str
    created_at: datetime
    latest: int
    n_versions: int
    updated_at: datetime


def _key(row: Any, name: str) -> VersionKey:
    return VersionKey(
        id=int(row.id),
        name=name,
        number=int(row.number),
        etag=row.etag,
        created_at=aware(row.created_at) or utc_now(),
        job_id=row.job_id,
    )


def _primitive_id(connection: Connection, name: str) -> int:
    found = connection.execute(select(_P.c.id).where(_P.c.name == name)).scalar()
    if found is None:
        raise RegistryNotFoundError(f"no primitive named {name!r}", field="name")
    return int(found)


def resolve(database: Database, name: str, alias: str = LATEST) -> VersionKey:
    """The version ``name@alias`` names.

    Raises
    ------
    RegistryNotFoundError
        Naming the primitive, or the alias, that does not exist.
    """
    with database.read() as connection:
        row = connection.execute(ALIAS_QUERY, {"name": name, "alias": alias}).first()
        if row is None:
            _primitive_id(connection, name)
            raise RegistryNotFoundError(f"primitive {name!r} has no alias {alias!r}", field="alias")
    return _key(row, name)


def version_key(database: Database, name: str, number: int) -> VersionKey:
    """Version ``number`` of ``name``.

    Raises :class:`RegistryNotFoundError` naming what is missing.
    """
    with database.read() as connection:
        row = connection.execute(NUMBER_QUERY, {"name": name, "number": number}).first()
        if row is None:
            _primitive_id(connection, name)
            raise RegistryNotFoundError(
                f"primitive {name!r} has no version {number}", field="number"
            )
    return _key(row, name)


def version_body(database: Database, version_id: int) -> str:
    """The record JSON of a version (immutable: cache it by ``version_id``)."""
    with database.read() as connection:
        body = connection.execute(select(_V.c.record_json).where(_V.c.id == version_id)).scalar()
    if body is None:
        raise RegistryNotFoundError(f"no version with id {version_id}", field="version")
    return str(body)


def figure_png(database: Database, name: str, number: int) -> tuple[VersionKey, bytes]:
    """The learning figure of a version (PNG bytes) and its key."""
    key = version_key(database, name, number)
    with database.read() as connection:
        png = connection.execute(select(_V.c.figure_png).where(_V.c.id == key.id)).scalar()
    if png is None:
        raise RegistryNotFoundError(f"version {number} of {name!r} has no figure", field="number")
    return key, bytes(png)


def get_primitive(database: Database, name: str) -> PrimitiveInfo:
    """A primitive with its versions' metadata and its aliases."""
    with database.read() as connection:
        row = connection.execute(select(_P).where(_P.c.name == name)).first()
        if row is None:
            raise RegistryNotFoundError(f"no primitive named {name!r}", field="name")
        alias_rows = connection.execute(
            select(_A.c.alias, _V.c.number)
            .join(_V, _V.c.id == _A.c.version_id)
            .where(_A.c.primitive_id == row.id)
            .order_by(_A.c.alias)
        ).all()
        version_rows = connection.execute(
            select(
                _V.c.number,
                _V.c.created_at,
                _V.c.job_id,
                _V.c.etag,
                _V.c.n_compliant_axes,
                _V.c.sources,
                _V.c.params,
                _V.c.package_version,
                _V.c.figure_png.is_not(None).label("has_figure"),
                func.substr(_V.c.record_json, 1, SCHEMA_HEAD_CHARS).label("head"),
            )
            .where(_V.c.primitive_id == row.id)
            .order_by(_V.c.number)
        ).all()
        run_rows = connection.execute(
            select(
                _V.c.number,
                func.count(_E.c.id),
                func.sum(case((_E.c.success, 1), else_=0)),
                func.max(_E.c.reported_at),
            )
            .join(_E, _E.c.version_id == _V.c.id)
            .where(_V.c.primitive_id == row.id)
            .group_by(_V.c.number)
        ).all()
    aliases = {alias: int(number) for alias, number in alias_rows}
    runs = {int(number): (int(n), int(ok or 0), aware(last)) for number, n, ok, last in run_rows}
    versions = [
        VersionMeta(
            number=int(v.number),
            created_at=aware(v.created_at) or utc_now(),
            job_id=v.job_id,
            etag=v.etag,
            n_compliant_axes=int(v.n_compliant_axes),
            sources=list(v.sources),
            params=dict(v.params),
            package_version=v.package_version,
            has_figure=bool(v.has_figure),
            aliases=sorted(a for a, n in aliases.items() if n == v.number),
            runs=runs.get(int(v.number), (0, 0, None))[0],
            successes=runs.get(int(v.number), (0, 0, None))[1],
            last_run_at=runs.get(int(v.number), (0, 0, None))[2],
            schema_version=body_schema_version(v.head),
        )
        for v in version_rows
    ]
    return PrimitiveInfo(
        name=row.name,
        created_at=aware(row.created_at) or utc_now(),
        aliases=aliases,
        versions=versions,
    )


def list_primitives(database: Database, limit: int = 1000) -> list[PrimitiveSummary]:
    """Every primitive with its latest version number, in name order."""
    query = (
        select(
            _P.c.name,
            _P.c.created_at,
            func.max(_V.c.number).label("latest"),
            func.count(_V.c.id).label("n_versions"),
            func.max(_V.c.created_at).label("updated_at"),
        )
        .join(_V, _V.c.primitive_id == _P.c.id)
        .group_by(_P.c.id, _P.c.name, _P.c.created_at)
        .order_by(_P.c.name)
        .limit(limit)
    )
    with database.read() as connection:
        rows = connection.execute(query).all()
    return [
        PrimitiveSummary(
            name=r.name,
            created_at=aware(r.created_at) or utc_now(),
            latest=int(r.latest),
            n_versions=int(r.n_versions),
            updated_at=aware(r.updated_at) or utc_now(),
        )
        for r in rows
    ]


def set_alias(database: Database, name: str, alias: str, number: int) -> VersionKey:
    """Point ``alias`` of ``name`` at version ``number`` (creating or moving it).

    Raises
    ------
    RegistryConflictError
        If ``alias`` is ``latest``: the registry keeps it on the newest version.
    RegistryNotFoundError
        If the primitive or the version does not exist.
    """
    if alias == LATEST:
        raise RegistryConflictError(
            f"alias {LATEST!r} is kept by the registry on the newest version; choose another",
            field="alias",
        )
    insert = sqlite_insert if database.is_sqlite else postgres_insert
    with database.write() as connection:
        row = connection.execute(NUMBER_QUERY, {"name": name, "number": number}).first()
        if row is None:
            _primitive_id(connection, name)
            raise RegistryNotFoundError(
                f"primitive {name!r} has no version {number}", field="version"
            )
        primitive_id = _primitive_id(connection, name)
        now = utc_now()
        connection.execute(
            insert(_A)
            .values(primitive_id=primitive_id, alias=alias, version_id=row.id, updated_at=now)
            .on_conflict_do_update(
                index_elements=["primitive_id", "alias"],
                set_={"version_id": row.id, "updated_at": now},
            )
        )
    return _key(row, name)


def delete_alias(database: Database, name: str, alias: str) -> None:
    """Remove ``alias`` of ``name``.

    Raises :class:`RegistryNotFoundError` or :class:`RegistryConflictError`.
    """
    if alias == LATEST:
        raise RegistryConflictError(f"alias {LATEST!r} cannot be removed", field="alias")
    with database.write() as connection:
        primitive_id = _primitive_id(connection, name)
        result = connection.execute(
            delete(_A).where(_A.c.primitive_id == primitive_id, _A.c.alias == alias)
        )
        if result.rowcount == 0:
            raise RegistryNotFoundError(f"primitive {name!r} has no alias {alias!r}", field="alias")


def record_execution(
    database: Database, name: str, number: int, report: dict[str, Any]
) -> dict[str, Any]:
    """Store an executor's report on a run of version ``number``; return it with its id."""
    key = version_key(database, name, number)
    values = {"id": str(uuid.uuid4()), "version_id": key.id, "reported_at": utc_now(), **report}
    with database.write() as connection:
        connection.execute(_E.insert().values(**values))
    values.pop("version_id")
    return {"name": name, "version": number, **values}


def list_executions(
    database: Database, name: str, number: int, limit: int = 100
) -> list[dict[str, Any]]:
    """The executions reported for version ``number``, newest first."""
    key = version_key(database, name, number)
    query = (
        select(_E).where(_E.c.version_id == key.id).order_by(_E.c.reported_at.desc()).limit(limit)
    )
    with database.read() as connection:
        rows = connection.execute(query).mappings().all()
    return [
        {
            "name": name,
            "version": number,
            **{k: v for k, v in row.items() if k != "version_id"},
            "reported_at": aware(row["reported_at"]),
        }
        for row in rows
    ]


__all__ = [
    "ALIAS_QUERY",
    "NUMBER_QUERY",
    "PrimitiveInfo",
    "PrimitiveSummary",
    "VersionKey",
    "VersionMeta",
    "delete_alias",
    "figure_png",
    "get_primitive",
    "list_executions",
    "list_primitives",
    "record_execution",
    "resolve",
    "set_alias",
    "version_body",
    "version_key",
]
