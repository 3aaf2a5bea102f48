"""Learning jobs: submit one, read them, and finish one by writing its version (or its failure).

A job's ``request`` is JSON: ``{"demonstrations": [{"log_id", "segment_id", "start_ns",
"end_ns"}, ...], "params": {...}, "tool": {...} | null}``, already resolved (a segment's log
and span are filled in at submission). Workers claim jobs in :mod:`services.worker.claim`.

:func:`complete_job` is the one place versions are made. In one transaction it marks the job
``done`` (only if the caller's claim is still the current one: same worker, same attempt),
numbers the version (previous + 1, under a row lock of the primitive on PostgreSQL, under
SQLite's writer lock otherwise), inserts it and moves ``latest`` to it. ``versions.job_id`` is
unique as well, so no retry of a job can ever leave two versions.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass
from datetime import datetime
from typing import Any, cast

from sqlalchemy import Connection, Table, func, select, update
from sqlalchemy.dialects.postgresql import insert as postgres_insert
from sqlalchemy.dialects.sqlite import insert as sqlite_insert
from sqlalchemy.engine import RowMapping

from cprim.services.registry.database import Database, aware
from cprim.services.registry.errors import LeaseLostError, RegistryNotFoundError
from cprim.services.registry.models import utc_now
from cprim.services.registry.primitives import LATEST, AliasRow, JobRow, PrimitiveRow, VersionRow

_JOBS = cast("Table", JobRow.__table__)
_VERSIONS = cast("Table", VersionRow.__table__)
_PRIMITIVES = cast("Table", PrimitiveRow.__table__)
_ALIASES = cast("Table", AliasRow.__table__)


@dataclass(frozen=True)
class JobInfo:
    """A job as the API shows it; ``version`` is the number of the version it made."""

    id: str
    name: str
    state: str
    request: dict[str, Any]
    attempts: int
    created_at: datetime
    started_at: datetime | None = None
    finished_at: datetime | None = None
    claimed_by: str | None = None
    claimed_until: datetime | None = None
    error_code: str | None = None
    error_message: str | None = None
    version: int | None = None


@dataclass(frozen=True)
class Claim:
    """A worker's claim on a job: valid while the job's ``claimed_by``/``attempts`` match."""

    job_id: str
    name: str
    worker_id: str
    attempt: int
    request: dict[str, Any]


@dataclass(frozen=True)
class NewVersion:
    """What a finished job writes: the record body and its provenance."""

    record_json: str
    etag: str
    n_compliant_axes: int
    sources: list[dict[str, Any]]
    params: dict[str, Any]
    package_version: str
    figure_png: bytes | None = None


@dataclass(frozen=True)
class VersionRef:
    """The identity of a written version."""

    id: int
    name: str
    number: int
    etag: str
    created_at: datetime
    job_id: str | None = None


def _job(row: RowMapping, version: int | None) -> JobInfo:
    return JobInfo(
        id=row["id"],
        name=row["name"],
        state=row["state"],
        request=dict(row["request"] or {}),
        attempts=int(row["attempts"]),
        created_at=aware(row["created_at"]) or utc_now(),
        started_at=aware(row["started_at"]),
        finished_at=aware(row["finished_at"]),
        claimed_by=row["claimed_by"],
        claimed_until=aware(row["claimed_until"]),
        error_code=row["error_code"],
        error_message=row["error_message"],
        version=version,
    )


def _job_query() -> Any:
    return select(_JOBS, _VERSIONS.c.number.label("version_number")).outerjoin(
        _VERSIONS, _VERSIONS.c.job_id == _JOBS.c.id
    )


def submit_job(database: Database, name: str, request: dict[str, Any]) -> JobInfo:
    """Queue a job to learn primitive ``name``; return it."""
    job_id = str(uuid.uuid4())
    with database.write() as connection:
        connection.execute(
            _JOBS.insert().values(
                id=job_id,
                name=name,
                state="queued",
                request=request,
                attempts=0,
                created_at=utc_now(),
            )
        )
    return get_job(database, job_id)


def get_job(database: Database, job_id: str) -> JobInfo:
    """The job ``job_id``. Raises :class:`RegistryNotFoundError` naming it if there is none."""
    with database.read() as connection:
        row = connection.execute(_job_query().where(_JOBS.c.id == job_id)).mappings().first()
    if row is None:
        raise RegistryNotFoundError(f"no job {job_id!r}", field="job_id")
    return _job(row, row["version_number"])


def list_jobs(
    database: Database, *, name: str | None = None, state: str | None = None, limit: int = 100
) -> list[JobInfo]:
    """Jobs, newest first, optionally of one primitive and/or in one state."""
    query = _job_query().order_by(_JOBS.c.created_at.desc()).limit(limit)
    if name is not None:
        query = query.where(_JOBS.c.name == name)
    if state is not None:
        query = query.where(_JOBS.c.state == state)
    with database.read() as connection:
        rows = connection.execute(query).mappings().all()
    return [_job(row, row["version_number"]) for row in rows]


def _mark(connection: Connection, claim: Claim, **values: Any) -> None:
    """Update the claimed job if the claim is still current; else :class:`LeaseLostError`."""
    result = connection.execute(
        update(_JOBS)
        .where(
            _JOBS.c.id == claim.job_id,
            _JOBS.c.state == "running",
            _JOBS.c.claimed_by == claim.worker_id,
            _JOBS.c.attempts == claim.attempt,
        )
        .values(claimed_until=None, finished_at=utc_now(), **values)
    )
    if result.rowcount != 1:
        raise LeaseLostError(
            f"job {claim.job_id}: the claim of {claim.worker_id} (attempt {claim.attempt}) "
            "is no longer current; another worker took the job over"
        )


def _locked_primitive_id(database: Database, connection: Connection, name: str) -> int:
    insert = postgres_insert if not database.is_sqlite else sqlite_insert
    connection.execute(
        insert(_PRIMITIVES)
        .values(name=name, created_at=utc_now())
        .on_conflict_do_nothing(index_elements=["name"])
    )
    query = select(_PRIMITIVES.c.id).where(_PRIMITIVES.c.name == name)
    if not database.is_sqlite:
        query = query.with_for_update()
    return int(connection.execute(query).scalar_one())


def complete_job(database: Database, claim: Claim, version: NewVersion) -> VersionRef:
    """Write the job's version and mark the job done, in one transaction.

    Raises
    ------
    LeaseLostError
        If the claim is no longer current (nothing is written).
    """
    insert = postgres_insert if not database.is_sqlite else sqlite_insert
    created_at = utc_now()
    with database.write() as connection:
        _mark(connection, claim, state="done", error_code=None, error_message=None)
        primitive_id = _locked_primitive_id(database, connection, claim.name)
        number = int(
            connection.execute(
                select(func.coalesce(func.max(_VERSIONS.c.number), 0) + 1).where(
                    _VERSIONS.c.primitive_id == primitive_id
                )
            ).scalar_one()
        )
        version_id = connection.execute(
            _VERSIONS.insert()
            .values(
                primitive_id=primitive_id,
                number=number,
                job_id=claim.job_id,
                record_json=version.record_json,
                etag=version.etag,
                n_compliant_axes=version.n_compliant_axes,
                sources=version.sources,
                params=version.params,
                package_version=version.package_version,
                figure_png=version.figure_png,
                created_at=created_at,
            )
            .returning(_VERSIONS.c.id)
        ).scalar_one()
        connection.execute(
            insert(_ALIASES)
            .values(
                primitive_id=primitive_id,
                alias=LATEST,
                version_id=version_id,
                updated_at=created_at,
            )
            .on_conflict_do_update(
                index_elements=["primitive_id", "alias"],
                set_={"version_id": version_id, "updated_at": created_at},
            )
        )
    return VersionRef(
        id=int(version_id),
        name=claim.name,
        number=number,
        etag=version.etag,
        created_at=created_at,
        job_id=claim.job_id,
    )


def fail_job(database: Database, claim: Claim, code: str, message: str) -> None:
    """Mark the claimed job failed for good, with why.

    Raises
    ------
    LeaseLostError
        If the claim is no longer current.
    """
    with database.write() as connection:
        _mark(connection, claim, state="failed", error_code=code, error_message=message)


__all__ = [
    "Claim",
    "JobInfo",
    "NewVersion",
    "VersionRef",
    "complete_job",
    "fail_job",
    "get_job",
    "list_jobs",
    "submit_job",
]
