"""Segments: the demonstrations found in a catalogued log, stored once, referred to by id.

A log is segmented the first time its segments are asked for
(:func:`services.registry.segments.ensure_segments`): its recording is read through
``pipeline.logs.read_recording`` and cut by ``pipeline.segmentation.segment`` (by the teach
events if the log has any, else where the tool moves and touches). The rows are written
with a unique ``(log_id, ordinal)``, so two requests racing to segment the same log leave
one set.
"""

from __future__ import annotations

import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from sqlalchemy import Table, select
from sqlalchemy.exc import IntegrityError

from cprim.services.registry.database import Database
from cprim.services.registry.errors import RegistryNotFoundError
from cprim.services.registry.models import utc_now
from cprim.services.registry.primitives import SegmentRow

if TYPE_CHECKING:
    from cprim.pipeline.logs import DecodeLimits

_S = cast("Table", SegmentRow.__table__)


@dataclass(frozen=True)
class SegmentInfo:
    """One stored segment: ``[start_ns, end_ns]`` of log ``log_id`` (header-stamp clock)."""

    id: str
    log_id: str
    ordinal: int
    start_ns: int
    end_ns: int
    label: str
    reason: str


def _info(row: Any) -> SegmentInfo:
    return SegmentInfo(
        id=row.id,
        log_id=row.log_id,
        ordinal=int(row.ordinal),
        start_ns=int(row.start_ns),
        end_ns=int(row.end_ns),
        label=row.label,
        reason=row.reason,
    )


def stored_segments(database: Database, log_id: str) -> list[SegmentInfo]:
    """The stored segments of ``log_id`` in time order (empty if not segmented yet)."""
    query = select(_S).where(_S.c.log_id == log_id).order_by(_S.c.ordinal)
    with database.read() as connection:
        return [_info(row) for row in connection.execute(query)]


def compute_segments(
    path: str | Path, limits: DecodeLimits | None = None
) -> list[tuple[int, int, str, str]]:
    """Cut the log at ``path`` into ``(start_ns, end_ns, label, reason)`` spans.

    ``limits`` bound what an MCAP log may decompress to (default: the pipeline's).

    Raises
    ------
    pipeline.errors.PipelineError
        If the log cannot be read (``LogTooLargeError`` past ``limits``) or its events
        cannot be interpreted.
    """
    from cprim.pipeline.logs import read_recording  # noqa: PLC0415 - numpy/scipy only when needed
    from cprim.pipeline.segmentation import segment  # noqa: PLC0415

    recording = read_recording(path, limits=limits)
    return [
        (s.start_ns, s.end_ns, s.label, str(s.reason))
        for s in segment(recording.demonstration, recording.events)
    ]


def store_segments(
    database: Database, log_id: str, spans: Sequence[tuple[int, int, str, str]]
) -> list[SegmentInfo]:
    """Store the spans of ``log_id`` unless stored already; return the stored segments."""
    if not spans:
        return []
    rows = [
        {
            "id": str(uuid.uuid4()),
            "log_id": log_id,
            "ordinal": ordinal,
            "start_ns": start,
            "end_ns": end,
            "label": label,
            "reason": reason,
            "created_at": utc_now(),
        }
        for ordinal, (start, end, label, reason) in enumerate(spans)
    ]
    try:
        with database.write() as connection:
            if connection.execute(select(_S.c.id).where(_S.c.log_id == log_id)).first() is None:
                connection.execute(_S.insert(), rows)
    except IntegrityError:
        pass  # a concurrent request stored the same log's segments first
    return stored_segments(database, log_id)


def ensure_segments(
    database: Database, log_id: str, path: str | Path, limits: DecodeLimits | None = None
) -> list[SegmentInfo]:
    """The segments of ``log_id``, computed from ``path`` and stored on the first call."""
    stored = stored_segments(database, log_id)
    if stored:
        return stored
    return store_segments(database, log_id, compute_segments(path, limits))


def get_segment(database: Database, segment_id: str) -> SegmentInfo:
    """The segment ``segment_id``. Raises :class:`RegistryNotFoundError` naming it."""
    with database.read() as connection:
        row = connection.execute(select(_S).where(_S.c.id == segment_id)).first()
    if row is None:
        raise RegistryNotFoundError(f"no segment {segment_id!r}", field="segment_id")
    return _info(row)


__all__ = [
    "SegmentInfo",
    "compute_segments",
    "ensure_segments",
    "get_segment",
    "store_segments",
    "stored_segments",
]
