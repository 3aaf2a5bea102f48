"""MCAP records read front to back with bounded decompression (no decompression bombs).

:func:`iter_records` is the one way the pipeline (and the services) walk an MCAP file. A
chunk's declared ``uncompressed_size`` is checked against :attr:`DecodeLimits.max_chunk_bytes`
before anything is decompressed, and the sum over the file against
:attr:`DecodeLimits.max_total_bytes`; the chunk is then decompressed as a stream that can
never give more than it declared, and its records are parsed one at a time as they come out
of the decompressor, so at most one record of a chunk is held at once. A chunk that
decompresses to more or fewer bytes than it declared, or fails its CRC, is corrupt.

**The default limits.** A long demonstration log is an hour of one robot at 1 kHz: a
``WrenchStamped`` record is about 100 bytes (31 of MCAP message header, 4 of CDR
encapsulation, 16 + frame id of ROS header, 48 of wrench) and a ``PoseStamped`` about 110,
so 210 kB/s, 0.76 GB an hour (the ingest's default rotation is an hour). The file limit is
1 GiB. Writers close chunks at 1 MiB (this project's ingest and writer) to 4 MiB (rosbag2's
MCAP storage); the chunk limit of 64 MiB leaves 16x that. A 26 kB zstd bomb that declares
256 MiB is refused before one byte is decompressed; one that declares 4 MiB per chunk stops
at the file limit.

**The compression ratio.** Past the first 64 MiB of a log, what it decompresses to may be at
most :attr:`DecodeLimits.max_compression_ratio` (1000) times the compressed bytes read so
far: the CPU a bomb costs is then bounded by its size, not only by the file limit (a 43 kB
file of zeros decompressed to the 1 GiB file limit took 15 s of CPU). The most compressible
legitimate log measured here, a robot at rest for 10 minutes at 1 kHz (only the stamps
change), is 15.7x with zstd (6.6x with lz4); recorded demonstrations are 1.8-3.4x. So 1000
is 60x above any demonstration log, while zeros reach 10,000x and more. A log holding other
topics (a camera's black frames, say) may exceed it: ``CPRIM_MAX_COMPRESSION_RATIO`` raises
it. The ratio is checked on the whole log so far, before each chunk is decompressed, so
many small chunks cannot slip under it.

:class:`DecodeBudget` is the count itself; the rosbag2 reader (:mod:`pipeline.logs.bag_limits`)
charges a bag's files, messages and SQLite rows to one budget.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import IO, Any

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import CRCValidationError, StreamReader

from cprim.pipeline.errors import CorruptLogError, LogTooLargeError

_MIB = 1024 * 1024
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE = 0x03, 0x04, 0x05
_RECORD_HEAD = struct.Struct("<BQ")


@dataclass(frozen=True)
class DecodeLimits:
    """How much a log may decompress to (module docstring for the defaults).

    Attributes
    ----------
    max_chunk_bytes
        Largest declared ``uncompressed_size`` of one chunk, and largest message outside a
        chunk (a rosbag2 SQLite row, a message decompressed alone), bytes.
    max_total_bytes
        Largest sum of the records of one log (a file, or a rosbag2 bag), bytes.
    max_compression_ratio
        Past ``ratio_floor_bytes``, the largest ratio of decompressed to compressed bytes.
    ratio_floor_bytes
        What a log may decompress to whatever its ratio, bytes.
    """

    max_chunk_bytes: int = 64 * _MIB
    max_total_bytes: int = 1024 * _MIB
    max_compression_ratio: int = 1000
    ratio_floor_bytes: int = 64 * _MIB

    def __post_init__(self) -> None:
        sizes = (self.max_chunk_bytes, self.max_total_bytes, self.ratio_floor_bytes)
        if min(*sizes, self.max_compression_ratio) < 1:
            raise ValueError("decode limits must be positive byte counts and ratios")


class DecodeBudget:
    """Counts one log's decompressed bytes against its :class:`DecodeLimits`.

    Parameters
    ----------
    where
        The log's name, the prefix of messages.
    limits
        The limits (default :class:`DecodeLimits`).
    unit
        What one log is, in messages (``"file"``, ``"bag"``).
    """

    def __init__(self, where: str, limits: DecodeLimits | None = None, unit: str = "file") -> None:
        self.where = where
        self.limits = limits or DecodeLimits()
        self.unit = unit
        self.used_bytes = 0
        self.compressed_bytes = 0

    def take(self, size_bytes: int, compressed_bytes: int, what: str) -> None:
        """Charge one chunk or message of ``size_bytes`` (``compressed_bytes`` as stored).

        ``what`` starts the message about it (``"a chunk declares"``, ``"a message has"``).

        Raises
        ------
        LogTooLargeError
            Before the caller decompresses anything: the record is over ``max_chunk_bytes``,
            the log over ``max_total_bytes`` or past the ratio allowed.
        """
        limits = self.limits
        if size_bytes > limits.max_chunk_bytes:
            raise LogTooLargeError(
                f"{self.where}: {what} {size_bytes} bytes uncompressed, more than the limit of "
                f"{limits.max_chunk_bytes} bytes per chunk (max_chunk_bytes)",
                limit="max_chunk_bytes",
                limit_bytes=limits.max_chunk_bytes,
            )
        self.used_bytes += size_bytes
        self.compressed_bytes += compressed_bytes
        if self.used_bytes > limits.max_total_bytes:
            raise LogTooLargeError(
                f"{self.where}: decompresses to more than the limit of "
                f"{limits.max_total_bytes} bytes per {self.unit} (max_total_bytes)",
                limit="max_total_bytes",
                limit_bytes=limits.max_total_bytes,
            )
        allowed = max(
            limits.ratio_floor_bytes, limits.max_compression_ratio * self.compressed_bytes
        )
        if self.used_bytes > allowed:
            raise LogTooLargeError(
                f"{self.where}: decompresses to {self.used_bytes} bytes from "
                f"{self.compressed_bytes}, more than the limit of "
                f"{limits.max_compression_ratio} times its compressed size "
                "(max_compression_ratio)",
                limit="max_compression_ratio",
                limit_bytes=allowed,
            )


class _BoundedChunkStream(io.RawIOBase):
    """A chunk's decompressed bytes as a stream that ends at its declared size."""

    def __init__(self, chunk: Chunk, where: str) -> None:
        self._where = where
        self._remaining = chunk.uncompressed_size
        self._crc = 0
        self._chunk = chunk
        self._source: IO[bytes] = _decompressor(chunk, where)

    def readable(self) -> bool:
        return True

    def read(self, size: int = -1) -> bytes:
        wanted = self._remaining if size < 0 else min(size, self._remaining)
        parts: list[bytes] = []
        while wanted > 0:
            try:
                block = self._source.read(wanted)
            except (zstandard.ZstdError, RuntimeError, OSError, EOFError) as exc:
                raise CorruptLogError(f"{self._where}: corrupt MCAP chunk ({exc})") from exc
            if not block:
                raise CorruptLogError(
                    f"{self._where}: corrupt MCAP chunk (fewer bytes than it declares)"
                )
            parts.append(block)
            wanted -= len(block)
        data = b"".join(parts)
        self._remaining -= len(data)
        self._crc = zlib.crc32(data, self._crc)
        return data

    def finish(self, expected_crc: int) -> None:
        """Check that nothing follows the declared size and that the CRC matches."""
        try:
            extra = self._source.read(1)
        except (zstandard.ZstdError, RuntimeError, OSError, EOFError) as exc:
            raise CorruptLogError(f"{self._where}: corrupt MCAP chunk ({exc})") from exc
        if extra:
            raise CorruptLogError(
                f"{self._where}: corrupt MCAP chunk (more bytes than it declares)"
            )
        if expected_crc not in (0, self._crc):
            cause = CRCValidationError(expected_crc, self._crc, self._chunk)
            raise CorruptLogError(f"{self._where}: corrupt MCAP chunk ({cause})") from cause


def _decompressor(chunk: Chunk, where: str) -> IO[bytes]:
    if chunk.compression == "zstd":
        # The window is what zstd allocates: no larger than the (bounded) chunk needs.
        window = max(1 << 10, 1 << max(chunk.uncompressed_size - 1, 1).bit_length())
        decompressor = zstandard.ZstdDecompressor(max_window_size=min(window, 1 << 31))
        reader: IO[bytes] = decompressor.stream_reader(chunk.data, read_across_frames=True)
        return reader
    if chunk.compression == "lz4":
        frame: IO[bytes] = lz4.frame.LZ4FrameFile(io.BytesIO(chunk.data), mode="rb")
        return frame
    if chunk.compression == "":
        return io.BytesIO(chunk.data)
    raise CorruptLogError(
        f"{where}: corrupt MCAP chunk (compression {chunk.compression!r} is not supported)"
    )


def _chunk_records(chunk: Chunk, where: str, budget: DecodeBudget) -> Iterator[Any]:
    budget.take(chunk.uncompressed_size, len(chunk.data), "a chunk declares")
    raw = _BoundedChunkStream(chunk, where)
    left = chunk.uncompressed_size
    while left > 0:
        if left < _RECORD_HEAD.size:
            raise CorruptLogError(f"{where}: corrupt MCAP chunk (ends inside a record header)")
        opcode, length = _RECORD_HEAD.unpack(raw.read(_RECORD_HEAD.size))
        left -= _RECORD_HEAD.size
        if length > left:
            raise CorruptLogError(f"{where}: corrupt MCAP chunk (a record longer than the chunk)")
        body = raw.read(length)
        left -= length
        record = _parse(opcode, body, where)
        if record is not None:
            yield record
    raw.finish(chunk.uncompressed_crc)


def _parse(opcode: int, body: bytes, where: str) -> Any:
    """The Message, Channel or Schema record of ``body``; ``None`` for other records."""
    stream = ReadDataStream(io.BytesIO(body))
    try:
        if opcode == _OP_MESSAGE:
            return Message.read(stream, len(body))
        if opcode == _OP_CHANNEL:
            return Channel.read(stream)
        if opcode == _OP_SCHEMA:
            return Schema.read(stream)
    except Exception as exc:
        raise CorruptLogError(f"{where}: corrupt MCAP chunk record ({type(exc).__name__})") from exc
    return None


def iter_records(
    stream: IO[bytes],
    size_bytes: int,
    where: str,
    limits: DecodeLimits | None = None,
    *,
    budget: DecodeBudget | None = None,
) -> Iterator[Any]:
    """Every record of an MCAP ``stream`` in file order, chunks opened with bounded output.

    Parameters
    ----------
    stream
        The file, at its start (magic bytes included).
    size_bytes
        The file's size: no record may be longer.
    where
        The file's name, the prefix of messages.
    limits
        The decompression limits (default :class:`DecodeLimits`).
    budget
        Charge this budget instead (a log of several files); ``limits`` is then unused.

    Raises
    ------
    LogTooLargeError
        A chunk declares more than ``max_chunk_bytes``, or the file more than
        ``max_total_bytes`` or past ``max_compression_ratio``; raised before the offending
        chunk is decompressed.
    CorruptLogError
        A chunk that does not decompress to what it declares, fails its CRC, or holds a
        bad record.
    mcap.exceptions.EndOfFile, struct.error, mcap.exceptions.RecordLengthLimitExceeded
        The file stops inside a record (a file cut short), as ``mcap``'s reader does.
    """
    budget = budget or DecodeBudget(where, limits)
    for record in _top_records(stream, size_bytes, budget):
        if isinstance(record, Chunk):
            yield from _chunk_records(record, where, budget)
        else:
            yield record


def iter_record_groups(
    stream: IO[bytes], size_bytes: int, where: str, limits: DecodeLimits | None = None
) -> Iterator[list[Any]]:
    """The records of :func:`iter_records`, each chunk's together once the chunk is checked.

    A chunk's records come as one list only after the whole chunk decompressed to what it
    declares and passed its CRC, so a bad chunk gives none of them (what a crash recovery
    copies); a record outside chunks is a list of one. At most one chunk's records are
    held: at most ``max_chunk_bytes``. Raises as :func:`iter_records`.
    """
    budget = DecodeBudget(where, limits)
    for record in _top_records(stream, size_bytes, budget):
        if isinstance(record, Chunk):
            yield list(_chunk_records(record, where, budget))
        else:
            yield [record]


def _top_records(stream: IO[bytes], size_bytes: int, budget: DecodeBudget) -> Iterator[Any]:
    """The file's records, chunks unopened; a message outside a chunk charged."""
    reader = StreamReader(
        stream, emit_chunks=True, validate_crcs=True, record_size_limit=size_bytes
    )
    for record in reader.records:
        if isinstance(record, Message):
            budget.take(len(record.data), len(record.data), "a message has")
        yield record


__all__ = ["DecodeBudget", "DecodeLimits", "iter_record_groups", "iter_records"]
