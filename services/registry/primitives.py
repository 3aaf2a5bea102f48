"""The primitive registry's tables (SQLAlchemy 2 ORM, on the catalog's declarative ``Base``).

- ``segments``: demonstrations cut out of a catalogued log (teach events or automatic).
- ``jobs``: a request to learn a primitive; claimed by a worker under a lease.
- ``primitives``: a name; it exists once its first version is written.
- ``versions``: immutable; ``number`` is the previous one plus 1, unique per primitive;
  ``record_json`` is the body served (the primitive record, byte for byte), ``etag`` its
  hash; ``job_id`` is unique, so a job retried after a crash never yields two versions.
- ``aliases``: a name for a version of a primitive; ``latest`` is kept by the registry.
- ``executions``: what an executor reports after running a version.
- ``tokens``: API bearer tokens, stored as the SHA-256 of the token, with their scopes.

Only portable types are used, as in :mod:`services.registry.models`.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    BigInteger,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import Mapped, mapped_column

from cprim.services.registry.models import Base, utc_now

#: States of a job: waiting, claimed by a worker, finished with a version, failed for good.
JOB_STATES = ("queued", "running", "done", "failed")
#: The alias the registry moves to every new version.
LATEST = "latest"


class SegmentRow(Base):
    """One demonstration's span within a log (``ordinal`` counts from 0 in time order)."""

    __tablename__ = "segments"
    __table_args__ = (UniqueConstraint("log_id", "ordinal", name="uq_segments_log_ordinal"),)

    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    log_id: Mapped[str] = mapped_column(ForeignKey("logs.id", ondelete="CASCADE"), index=True)
    ordinal: Mapped[int] = mapped_column(Integer)
    start_ns: Mapped[int] = mapped_column(BigInteger)
    end_ns: Mapped[int] = mapped_column(BigInteger)
    label: Mapped[str] = mapped_column(Text, default="")
    reason: Mapped[str] = mapped_column(String(32))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class JobRow(Base):
    """A request to learn primitive ``name`` from demonstrations (``request`` JSON).

    ``claimed_by``/``claimed_until`` are the lease of the worker running it; ``attempts``
    counts claims, so a completion can check that its claim is still the current one.
    """

    __tablename__ = "jobs"
    __table_args__ = (Index("ix_jobs_state_created", "state", "created_at"),)

    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    name: Mapped[str] = mapped_column(String(64), index=True)
    state: Mapped[str] = mapped_column(String(16))
    request: Mapped[dict[str, Any]] = mapped_column(JSON)
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    claimed_by: Mapped[str | None] = mapped_column(String(128), nullable=True)
    claimed_until: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    error_code: Mapped[str | None] = mapped_column(String(64), nullable=True)
    error_message: Mapped[str | None] = mapped_column(Text, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    started_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)


class PrimitiveRow(Base):
    """A primitive's name (``^[a-z0-9][a-z0-9._-]{0,63}$``)."""

    __tablename__ = "primitives"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    name: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class VersionRow(Base):
    """One immutable version of a primitive: the record served, its provenance, its figure."""

    __tablename__ = "versions"
    __table_args__ = (
        UniqueConstraint("primitive_id", "number", name="uq_versions_primitive_number"),
        UniqueConstraint("job_id", name="uq_versions_job"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    primitive_id: Mapped[int] = mapped_column(ForeignKey("primitives.id", ondelete="CASCADE"))
    number: Mapped[int] = mapped_column(Integer)
    job_id: Mapped[str | None] = mapped_column(ForeignKey("jobs.id"), nullable=True)
    record_json: Mapped[str] = mapped_column(Text)
    etag: Mapped[str] = mapped_column(String(80))
    n_compliant_axes: Mapped[int] = mapped_column(Integer)
    sources: Mapped[list[dict[str, Any]]] = mapped_column(JSON)
    params: Mapped[dict[str, Any]] = mapped_column(JSON)
    package_version: Mapped[str] = mapped_column(String(64))
    figure_png: Mapped[bytes | None] = mapped_column(LargeBinary, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class AliasRow(Base):
    """``alias`` of primitive ``primitive_id`` names version ``version_id``."""

    __tablename__ = "aliases"
    __table_args__ = (UniqueConstraint("primitive_id", "alias", name="uq_aliases_primitive_alias"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    primitive_id: Mapped[int] = mapped_column(ForeignKey("primitives.id", ondelete="CASCADE"))
    alias: Mapped[str] = mapped_column(String(64))
    version_id: Mapped[int] = mapped_column(ForeignKey("versions.id", ondelete="CASCADE"))
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class ExecutionRow(Base):
    """An executor's report on one run of a version."""

    __tablename__ = "executions"

    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    version_id: Mapped[int] = mapped_column(
        ForeignKey("versions.id", ondelete="CASCADE"), index=True
    )
    robot: Mapped[str] = mapped_column(String(255), default="")
    success: Mapped[bool] = mapped_column(Boolean)
    final_position_m: Mapped[list[float]] = mapped_column(JSON)
    final_orientation_xyzw: Mapped[list[float] | None] = mapped_column(JSON, nullable=True)
    peak_force_n: Mapped[float] = mapped_column(Float)
    duration_s: Mapped[float] = mapped_column(Float)
    stop_reason: Mapped[str] = mapped_column(String(64), default="")
    reported_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class TokenRow(Base):
    """An API token: only the SHA-256 of the token is stored, never the token."""

    __tablename__ = "tokens"

    id: Mapped[str] = mapped_column(String(16), primary_key=True)
    token_sha256: Mapped[str] = mapped_column(String(64), unique=True)
    scopes: Mapped[list[str]] = mapped_column(JSON)
    label: Mapped[str] = mapped_column(String(255), default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    revoked_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    robot: Mapped[str | None] = mapped_column(String(64), nullable=True)


__all__ = [
    "JOB_STATES",
    "LATEST",
    "AliasRow",
    "ExecutionRow",
    "JobRow",
    "PrimitiveRow",
    "SegmentRow",
    "TokenRow",
    "VersionRow",
]
