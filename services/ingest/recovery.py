"""Recovery of files left unfinished by a crash (no summary, no footer, maybe a torn chunk).

On start the ingest looks at every ``.mcap`` under its data directory. A file that does
not end with the MCAP magic is read front to back up to the last complete record, with the
bounded reader (:func:`pipeline.logs.mcap_stream.iter_record_groups`: the decode limits
``CPRIM_MAX_CHUNK_BYTES`` / ``CPRIM_MAX_DECOMPRESSED_BYTES`` / ``CPRIM_MAX_COMPRESSION_RATIO``,
CRCs checked, a chunk copied only once all of it checked out). Every complete message, with
its schema, channel and times, and every metadata record are rewritten into a new file that
gets a summary, plus a ``cprim_recovery`` metadata record saying what happened. The new file
replaces the original atomically (``os.replace`` after fsync), and the catalog row becomes
``recovered`` with the recovered counts, span and teach events. A file past a decode limit
is not rewritten (what follows the limit would be lost): it is kept as it is and its row
marked ``failed``, with a log line naming the limit. A teach event that does not decode
stays in the file but not in the catalog; recovery counts them (``bad_teach_events``, in the
log line, the ``cprim_recovery`` record and the ingest's ``bad_teach_event`` problems), as
the recorder does. Catalog rows still ``recording`` whose file is complete (a crash between
the footer and the catalog update) are closed from the file's summary.
"""

from __future__ import annotations

import hashlib
import logging
import os
import struct
from collections import Counter
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError
from mcap.writer import IndexType, Writer

from cprim.pipeline.errors import CorruptLogError, LogTooLargeError
from cprim.pipeline.logs import DecodeLimits, ros2
from cprim.pipeline.logs.mcap_stream import iter_record_groups
from cprim.services.ingest.errors import RecoveryError
from cprim.services.ingest.logfile import COMPRESSION, INDEX_TYPES, METADATA_NAME, RECORDER_NAME
from cprim.services.ingest.recorder import data_files, teach_event
from cprim.services.limits import limit_message
from cprim.services.registry.catalog import Catalog, TeachEvent
from cprim.services.registry.errors import CatalogError

_MAGIC = b"\x89MCAP0\r\n"
#: The crash point: a record cut short, a chunk torn (it fails to decompress or its CRC).
_OUT_OF_DATA = (McapError, struct.error, CRCValidationError, EOFError, CorruptLogError)
#: Name of the metadata record a recovered file carries.
RECOVERY_METADATA = "cprim_recovery"

logger = logging.getLogger("cprim.ingest")


@dataclass(frozen=True)
class Recovered:
    """What recovery made of one file."""

    path: Path
    messages: int
    original_bytes: int
    robot: str
    start_ns: int | None
    end_ns: int | None
    topics: dict[str, str]
    message_counts: dict[str, int]
    teach_events: tuple[TeachEvent, ...]
    sha256: str
    size_bytes: int
    bad_teach_events: int = 0


def is_complete(path: Path) -> bool:
    """Whether ``path`` ends with the MCAP magic (it was finished: summary and footer)."""
    size = path.stat().st_size
    if size < 2 * len(_MAGIC):
        return False
    with path.open("rb") as stream:
        stream.seek(size - len(_MAGIC))
        return stream.read() == _MAGIC


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _fsync_dir(directory: Path) -> None:
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class _Rewriter:
    """Copy the records of an unfinished file into a new writer, as they are read."""

    def __init__(self, writer: Writer) -> None:
        self.writer = writer
        self.header: Header | None = None
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: list[Metadata] = []
        self.new_ids: dict[int, int] = {}
        self._schema_ids: dict[int, int] = {}
        self.counts: Counter[str] = Counter()
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.teach: list[TeachEvent] = []
        self.bad_teach = 0

    def copy(self, record: object) -> bool:
        """Copy one record; return ``False`` if the file does not start with a header."""
        if isinstance(record, Header):
            self.header = record
            self.writer.start(profile=record.profile, library=record.library)
        elif self.header is None:
            return False
        elif isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Metadata):
            self.metadata.append(record)
            self.writer.add_metadata(record.name, record.metadata)
        elif isinstance(record, Message) and record.channel_id in self.channels:
            self._message(record)
        return True

    def msgtype(self, channel: Channel) -> str:
        schema = self.schemas.get(channel.schema_id)
        return "" if schema is None else schema.name

    def _message(self, record: Message) -> None:
        channel = self.channels[record.channel_id]
        new_id = self.new_ids.get(record.channel_id)
        if new_id is None:
            schema = self.schemas.get(channel.schema_id)
            schema_id = 0
            if schema is not None:
                schema_id = self._schema_ids.get(schema.id, 0)
                if not schema_id:
                    schema_id = self.writer.register_schema(
                        schema.name, schema.encoding, schema.data
                    )
                    self._schema_ids[schema.id] = schema_id
            new_id = self.writer.register_channel(
                channel.topic, channel.message_encoding, schema_id, dict(channel.metadata)
            )
            self.new_ids[record.channel_id] = new_id
        self.writer.add_message(
            new_id, record.log_time, record.data, record.publish_time, record.sequence
        )
        self.counts[channel.topic] += 1
        if self.start_ns is None or record.log_time < self.start_ns:
            self.start_ns = record.log_time
        if self.end_ns is None or record.log_time > self.end_ns:
            self.end_ns = record.log_time
        if self.msgtype(channel) == ros2.TEACH_EVENT:
            event = teach_event(record.data, record.log_time)
            if event is None:
                self.bad_teach += 1
            else:
                self.teach.append(event)

    def robot(self) -> str:
        """The robot named by the ``cprim`` metadata record (``""`` if none)."""
        for record in self.metadata:
            if record.name == METADATA_NAME:
                return record.metadata.get("robot", "")
        return ""


def _rewrite(
    source: Path, out_path: Path, compression: str, limits: DecodeLimits | None, *, empty: bool
) -> _Rewriter:
    """Copy ``source`` into ``out_path``; ``empty``: for a file with no message left.

    Without messages the chunk index, schema and channel groups of the summary would be
    empty, which ``pymcap-cli doctor`` rejects; an empty file is written without them.

    Raises
    ------
    RecoveryError
        Not an MCAP file, or past a decode limit (naming it).
    """
    original_bytes = source.stat().st_size
    with source.open("rb") as stream, out_path.open("wb") as out:
        rewriter = _Rewriter(
            Writer(
                out,
                compression=COMPRESSION[compression],
                index_types=IndexType.METADATA if empty else INDEX_TYPES,
                repeat_schemas=not empty,
                repeat_channels=not empty,
                enable_data_crcs=True,
            )
        )
        try:
            for group in iter_record_groups(stream, original_bytes, str(source), limits):
                if not all(rewriter.copy(record) for record in group):
                    break
        except LogTooLargeError as exc:
            raise RecoveryError(f"cannot recover: {limit_message(exc)}") from None
        except _OUT_OF_DATA:
            pass  # the crash point: everything before it is in the new file
        if rewriter.header is None:
            raise RecoveryError(f"{source}: not an MCAP file (no header record)")
        rewriter.writer.add_metadata(
            RECOVERY_METADATA,
            {
                "recovered_at": datetime.now(UTC).isoformat(),
                "recovered_by": RECORDER_NAME,
                "original_bytes": str(original_bytes),
                "messages": str(sum(rewriter.counts.values())),
                "bad_teach_events": str(rewriter.bad_teach),
            },
        )
        rewriter.writer.finish()  # type: ignore[no-untyped-call]
        out.flush()
        os.fsync(out.fileno())
    return rewriter


def recover_file(
    path: Path, *, compression: str = "zstd", limits: DecodeLimits | None = None
) -> Recovered:
    """Rewrite the complete messages of an unfinished file; replace it atomically.

    ``limits``: the decode limits (default :class:`~pipeline.logs.DecodeLimits`).

    Raises
    ------
    RecoveryError
        If the file is not MCAP at all, passes a decode limit, or cannot be rewritten (the
        original is kept).
    """
    tmp = path.with_name(path.name + ".recovering")
    try:
        original_bytes = path.stat().st_size
        rewriter = _rewrite(path, tmp, compression, limits, empty=False)
        if not rewriter.counts:
            rewriter = _rewrite(path, tmp, compression, limits, empty=True)
    except (RecoveryError, OSError) as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, RecoveryError):
            raise
        raise RecoveryError(f"{path}: cannot recover ({exc.strerror or exc})") from None
    tmp.replace(path)
    _fsync_dir(path.parent)
    topics = {
        channel.topic: rewriter.msgtype(channel)
        for channel_id, channel in rewriter.channels.items()
        if channel_id in rewriter.new_ids
    }
    return Recovered(
        path=path,
        messages=sum(rewriter.counts.values()),
        original_bytes=original_bytes,
        robot=rewriter.robot(),
        start_ns=rewriter.start_ns,
        end_ns=rewriter.end_ns,
        topics=topics,
        message_counts=dict(rewriter.counts),
        teach_events=tuple(sorted(rewriter.teach, key=lambda event: event.t_ns)),
        sha256=_sha256(path),
        size_bytes=path.stat().st_size,
        bad_teach_events=rewriter.bad_teach,
    )


def _summary(path: Path) -> tuple[dict[str, str], dict[str, int], int | None, int | None]:
    """Topics, counts and span of a complete file, from its summary."""
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    if summary is None or summary.statistics is None:
        return {}, {}, None, None
    stats = summary.statistics
    topics = {
        channel.topic: summary.schemas[channel.schema_id].name
        if channel.schema_id in summary.schemas
        else ""
        for channel in summary.channels.values()
    }
    counts: Counter[str] = Counter()
    for channel_id, count in stats.channel_message_counts.items():
        counts[summary.channels[channel_id].topic] += count
    start = stats.message_start_time if stats.message_count else None
    end = stats.message_end_time if stats.message_count else None
    return topics, dict(counts), start, end


def recover_unfinished(
    data_dir: Path,
    catalog: Catalog,
    *,
    compression: str = "zstd",
    limits: DecodeLimits | None = None,
) -> list[Recovered]:
    """Recover every unfinished file under ``data_dir`` and bring the catalog up to date.

    Files that cannot be recovered are logged and marked ``failed``; the rest of the
    start-up goes on. Each returned :class:`Recovered` counts its undecodable teach events.
    """
    for leftover in data_dir.glob("*/*.mcap.recovering"):
        leftover.unlink()
    recovered: list[Recovered] = []
    for path in data_files(data_dir):
        row = catalog.find_by_path(path)
        if is_complete(path):
            if row is None:
                _register_complete(catalog, path)
            continue
        try:
            result = recover_file(path, compression=compression, limits=limits)
        except RecoveryError as exc:
            logger.error("%s", exc)
            if row is not None:
                catalog.update(row.id, status="failed")
            continue
        fields = {
            "status": "recovered",
            "start_ns": result.start_ns,
            "end_ns": result.end_ns,
            "topics": result.topics,
            "message_counts": result.message_counts,
            "sha256": result.sha256,
            "size_bytes": result.size_bytes,
        }
        if row is None:
            row = catalog.register(robot=result.robot or path.parent.name, path=path)
        catalog.update(row.id, **fields)
        catalog.set_teach_events(row.id, result.teach_events)
        logger.warning(
            "recovered %s: %d messages (%d bytes before the crash)%s",
            path,
            result.messages,
            result.original_bytes,
            f"; {result.bad_teach_events} teach events do not decode (kept in the file, "
            "not catalogued)"
            if result.bad_teach_events
            else "",
        )
        recovered.append(result)
    _close_stale_rows(catalog)
    return recovered


def _closed_fields(path: Path) -> dict[str, Any]:
    topics, counts, start, end = _summary(path)
    return {
        "status": "closed",
        "topics": topics,
        "message_counts": counts,
        "start_ns": start,
        "end_ns": end,
        "sha256": _sha256(path),
        "size_bytes": path.stat().st_size,
    }


def _register_complete(catalog: Catalog, path: Path) -> None:
    """A finished file with no catalog row (a crash before its registration)."""
    try:
        robot = path.parent.name.replace("__", "/")
        record = catalog.register(robot=robot, path=path)
        catalog.update(record.id, **_closed_fields(path))
    except (OSError, McapError, CatalogError) as exc:
        logger.error("%s: cannot register it (%s)", path, exc)


def _close_stale_rows(catalog: Catalog) -> None:
    """Rows still ``recording`` after recovery: close them from the file, or mark failed."""
    for row in catalog.list(status="recording"):
        path = Path(row.path)
        try:
            if not path.is_file():
                catalog.update(row.id, status="failed")
                continue
            catalog.update(row.id, **_closed_fields(path))
        except (OSError, McapError, CatalogError) as exc:
            logger.error("%s: cannot close its catalog row (%s)", path, exc)
