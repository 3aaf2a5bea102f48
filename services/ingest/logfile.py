"""One MCAP file being recorded: the ROS 2 profile, crash-safe flushing, a full disk.

The file is written by ``mcap.writer.Writer`` (chunked, CRCs, chunk + message + metadata
indexes: that set passes ``pymcap-cli doctor``) into a :class:`GuardedStream`, which
writes through to the file descriptor. When the disk refuses a write (``ENOSPC``, ``EIO``)
the stream keeps the unwritten bytes in memory, in order, and writes them on a later
:meth:`GuardedStream.retry`; the file on disk is then always a prefix of the file the
writer produced, so nothing that was accepted is lost once space returns, and a crash in
between leaves a file that recovery can read up to its last complete chunk.
"""

from __future__ import annotations

import errno
import hashlib
import os
import socket
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Protocol

from mcap.writer import CompressionType, IndexType, Writer

from cprim.pipeline.logs import ros2

#: Index types of every file: with a metadata record, this set passes ``pymcap-cli doctor``.
INDEX_TYPES = IndexType.CHUNK | IndexType.MESSAGE | IndexType.METADATA
COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
#: Name of the metadata record naming the robot and the recorder.
METADATA_NAME = "cprim"
RECORDER_NAME = "compliant-primitives ingest"

try:
    PACKAGE_VERSION = version("compliant-primitives")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    PACKAGE_VERSION = "0"


class FileTarget(Protocol):
    """Where a file's bytes go: a file descriptor, or a test's failing disk."""

    def write(self, data: memoryview) -> int:
        """Write some of ``data``; return how many bytes (may be fewer), or raise OSError."""

    def sync(self) -> None:
        """Make the written bytes durable (fsync)."""

    def close(self) -> None:
        """Close the target."""


class OsFile:
    """A :class:`FileTarget` on a new file (``O_EXCL``: never overwrites)."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)

    def write(self, data: memoryview) -> int:
        return os.write(self._fd, data)

    def sync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        os.close(self._fd)


Opener = Callable[[Path], FileTarget]


class GuardedStream:
    """The binary stream the MCAP writer writes to; survives a disk that refuses writes.

    Parameters
    ----------
    target
        The file.
    on_error
        Called with the ``OSError`` each time a write or sync fails (from the writing
        thread); the bytes stay pending.
    """

    def __init__(self, target: FileTarget, on_error: Callable[[OSError], None]) -> None:
        self._target = target
        self._on_error = on_error
        self._position = 0
        self._pending = bytearray()
        self._sha256 = hashlib.sha256()
        self.durable_bytes = 0

    @property
    def pending_bytes(self) -> int:
        """Bytes accepted but not yet written to the file."""
        return len(self._pending)

    def _write_out(self, view: memoryview) -> memoryview:
        """Write ``view``; return what could not be written (empty on success)."""
        try:
            while view:
                written = self._target.write(view)
                self.durable_bytes += written
                view = view[written:]
        except OSError as exc:
            self._on_error(exc)
        return view

    def write(self, data: bytes | bytearray | memoryview) -> int:
        size = len(data)
        self._position += size
        self._sha256.update(data)
        if self._pending:
            self._pending += data
        else:
            rest = self._write_out(memoryview(data))
            if rest:
                self._pending += rest
        return size

    def tell(self) -> int:
        return self._position

    def retry(self) -> bool:
        """Try to write the pending bytes; return whether none are left."""
        if self._pending:
            rest = self._write_out(memoryview(self._pending))
            self._pending = bytearray(rest)
        return not self._pending

    def flush(self) -> None:
        self.retry()

    def sync(self) -> bool:
        """Write what is pending and fsync; return whether everything is durable."""
        if not self.retry():
            return False
        try:
            self._target.sync()
        except OSError as exc:
            self._on_error(exc)
            return False
        return True

    def fsync(self) -> bool:
        """Fsync what has been written, without writing what is pending.

        Safe to call from another thread than the writer's (it does not touch the pending
        bytes); returns whether the file was in sync (nothing pending, fsync succeeded).
        """
        if self._pending:
            return False
        try:
            self._target.sync()
        except OSError as exc:
            self._on_error(exc)
            return False
        return True

    def sha256(self) -> str:
        """SHA-256 of every byte written to the stream (the file, once nothing is pending)."""
        return self._sha256.hexdigest()

    def close(self) -> None:
        self._target.close()


def error_kind(exc: OSError) -> str:
    """The problem kind of a write error: ``disk_full`` (ENOSPC, EDQUOT) or ``write_error``."""
    return "disk_full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else "write_error"


@dataclass(eq=False)
class LogFile:
    """One open MCAP file of one robot (see the module docstring).

    Use :meth:`open`. Not thread-safe: the recorder calls it under its lock, except
    :meth:`finish` and :meth:`sync`, which run once nothing else uses the file.
    """

    path: Path
    robot: str
    log_id: str
    stream: GuardedStream
    writer: Writer
    opened_mono_s: float
    start_ns: int = 0
    end_ns: int = 0
    topics: dict[int, tuple[str, str]] = field(default_factory=dict)
    counts: list[int] = field(default_factory=lambda: [0])
    schema_ids: dict[str, int] = field(default_factory=dict)
    teach_pending: list[tuple[int, bytes]] = field(default_factory=list)
    rotate_at_mono_s: float | None = None
    registered: bool = False
    #: Monotonic time of the file's last teach event (its opening before one).
    taught_mono_s: float | None = None
    #: Whether a demonstration is open (a ``start`` not yet stopped or discarded).
    demonstrating: bool = False

    @classmethod
    def open(
        cls,
        path: Path,
        *,
        robot: str,
        log_id: str,
        session: str,
        part: int,
        target: FileTarget,
        compression: str,
        chunk_bytes: int,
        on_error: Callable[[OSError], None],
        opened_mono_s: float,
    ) -> LogFile:
        """Start a file: header (profile ``ros2``) and the ``cprim`` metadata record."""
        stream = GuardedStream(target, on_error)
        writer = Writer(
            stream,  # type: ignore[arg-type]
            chunk_size=chunk_bytes,
            compression=COMPRESSION[compression],
            index_types=INDEX_TYPES,
            enable_data_crcs=True,
        )
        writer.start(profile="ros2", library=f"{RECORDER_NAME} {PACKAGE_VERSION}")
        writer.add_metadata(
            METADATA_NAME,
            {
                "robot": robot,
                "recorder": RECORDER_NAME,
                "version": PACKAGE_VERSION,
                "host": socket.gethostname(),
                "session": session,
                "part": str(part),
                "log_id": log_id,
            },
        )
        return cls(path, robot, log_id, stream, writer, opened_mono_s)

    def register_channel(self, topic: str, msgtype: str, type_hash: str) -> int:
        """Add a ``cdr`` channel (and its ``ros2msg`` schema once); return its id."""
        schema_id = self.schema_ids.get(msgtype)
        if schema_id is None:
            schema_id = self.writer.register_schema(
                name=msgtype, encoding=ros2.SCHEMA_ENCODING, data=ros2.msgdef(msgtype).encode()
            )
            self.schema_ids[msgtype] = schema_id
        metadata = {"offered_qos_profiles": ""}
        if type_hash.startswith("RIHS"):
            metadata["topic_type_hash"] = type_hash
        channel_id = self.writer.register_channel(
            topic=topic,
            message_encoding=ros2.MESSAGE_ENCODING,
            schema_id=schema_id,
            metadata=metadata,
        )
        self.topics[channel_id] = (topic, msgtype)
        self.counts.append(0)
        return channel_id

    @property
    def size_bytes(self) -> int:
        """Bytes in the file so far (written or pending), not counting the open chunk."""
        return self.stream.tell()

    def message_counts(self) -> dict[str, int]:
        """Messages per MCAP topic."""
        counts: dict[str, int] = {}
        for channel_id, (topic, _type) in self.topics.items():
            counts[topic] = counts.get(topic, 0) + self.counts[channel_id]
        return counts

    def topic_types(self) -> dict[str, str]:
        """MCAP topic -> ROS type."""
        return dict(self.topics.values())

    def flush(self) -> None:
        """Close the open chunk and hand every byte to the file (crash-safe up to here)."""
        self.writer.flush()  # type: ignore[no-untyped-call]

    def finish(self) -> bool:
        """Write the summary and footer, fsync and close; return whether all is on disk."""
        self.writer.finish()  # type: ignore[no-untyped-call]
        durable = self.stream.sync()
        if durable:
            self.stream.close()
        return durable
