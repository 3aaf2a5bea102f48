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

from pipeline.errors import CorruptLogError, LogTooLargeError

_MIB = 1024 * 1024
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE = 0x03, 0x04, 0x05
_RECORD_HEAD = struct.Struct("<BQ")


@dataclass(frozen=True)
class DecodeLimits:
    """How much an MCAP file may decompress to (module docstring for the defaults).

    Attributes
    ----------
    max_chunk_bytes
        Largest declared ``uncompressed_size`` of one chunk, bytes.
    max_total_bytes
        Largest sum of the records of one file (chunks decompressed), bytes.
    """

    max_chunk_bytes: int = 64 * _MIB
    max_total_bytes: int = 1024 * _MIB

    def __post_init__(self) -> None:
        if self.max_chunk_bytes < 1 or self.max_total_bytes < 1:
            raise ValueError("decode limits must be positive byte counts")


class _Budget:
    """Counts a file's decompressed bytes against the per-file limit."""

    def __init__(self, where: str, limits: DecodeLimits) -> None:
        self.where = where
        self.limits = limits
        self.used_bytes = 0

    def take(self, size_bytes: int) -> None:
        self.used_bytes += size_bytes
        if self.used_bytes > self.limits.max_total_bytes:
            raise LogTooLargeError(
                f"{self.where}: decompresses to more than the limit of "
                f"{self.limits.max_total_bytes} bytes per file (max_total_bytes)",
                limit="max_total_bytes",
                limit_bytes=self.limits.max_total_bytes,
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


def _chunk_records(chunk: Chunk, where: str, budget: _Budget) -> Iterator[Any]:
    limits = budget.limits
    if chunk.uncompressed_size > limits.max_chunk_bytes:
        raise LogTooLargeError(
            f"{where}: a chunk declares {chunk.uncompressed_size} bytes uncompressed, more "
            f"than the limit of {limits.max_chunk_bytes} bytes per chunk (max_chunk_bytes)",
            limit="max_chunk_bytes",
            limit_bytes=limits.max_chunk_bytes,
        )
    budget.take(chunk.uncompressed_size)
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
    stream: IO[bytes], size_bytes: int, where: str, limits: DecodeLimits | None = None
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

    Raises
    ------
    LogTooLargeError
        A chunk declares more than ``max_chunk_bytes``, or the file more than
        ``max_total_bytes``; raised before the offending chunk is decompressed.
    CorruptLogError
        A chunk that does not decompress to what it declares, fails its CRC, or holds a
        bad record.
    mcap.exceptions.EndOfFile, struct.error, mcap.exceptions.RecordLengthLimitExceeded
        The file stops inside a record (a file cut short), as ``mcap``'s reader does.
    """
    budget = _Budget(where, limits or DecodeLimits())
    reader = StreamReader(
        stream, emit_chunks=True, validate_crcs=True, record_size_limit=size_bytes
    )
    for record in reader.records:
        if isinstance(record, Chunk):
            yield from _chunk_records(record, where, budget)
            continue
        if isinstance(record, Message):
            budget.take(len(record.data))
        yield record


__all__ = ["DecodeLimits", "iter_records"]
