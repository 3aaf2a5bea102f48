"""The catalog's tables (SQLAlchemy 2 ORM): recorded logs and their teach events.

The same tables run on SQLite (the embedded default, one file under the data directory)
and PostgreSQL (a fleet): only portable column types are used (``JSON``, ``BigInteger`` for
nanosecond times, timezone-aware ``DateTime``).
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import JSON, BigInteger, DateTime, ForeignKey, Integer, String, Text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

#: The states of a log file: being written, closed cleanly, rewritten after a crash, or
#: given up on (the file could not be finished or recovered).
LOG_STATUSES = ("recording", "closed", "recovered", "failed")
#: The teach events a ``cprim_msgs/msg/TeachEvent`` may carry.
TEACH_EVENTS = ("start", "stop", "discard")


def utc_now() -> datetime:
    """The current time, timezone-aware UTC."""
    return datetime.now(UTC)


class Base(DeclarativeBase):
    """Declarative base of the catalog's tables."""


class LogRow(Base):
    """One MCAP file: which robot, where, what time span, which topics, in what state."""

    __tablename__ = "logs"

    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    robot: Mapped[str] = mapped_column(String(255), index=True)
    path: Mapped[str] = mapped_column(Text, unique=True)
    start_ns: Mapped[int | None] = mapped_column(BigInteger, nullable=True)
    end_ns: Mapped[int | None] = mapped_column(BigInteger, nullable=True)
    topics: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    message_counts: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    sha256: Mapped[str | None] = mapped_column(String(64), nullable=True)
    size_bytes: Mapped[int | None] = mapped_column(BigInteger, nullable=True)
    status: Mapped[str] = mapped_column(String(16), index=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)

    teach_events: Mapped[list[TeachEventRow]] = relationship(
        back_populates="log", cascade="all, delete-orphan", order_by="TeachEventRow.t_ns"
    )


class TeachEventRow(Base):
    """One teach event (start / stop / discard of a demonstration) recorded in a log."""

    __tablename__ = "teach_events"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    log_id: Mapped[str] = mapped_column(ForeignKey("logs.id", ondelete="CASCADE"), index=True)
    t_ns: Mapped[int] = mapped_column(BigInteger)
    event: Mapped[str] = mapped_column(String(16))
    label: Mapped[str] = mapped_column(Text, default="")

    log: Mapped[LogRow] = relationship(back_populates="teach_events")
