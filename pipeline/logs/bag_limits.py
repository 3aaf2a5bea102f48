"""A rosbag2 folder checked against the decode limits before rosbags reads it.

rosbags expands whole what it decompresses: an MCAP chunk (while opening too, for a file
without a summary), a message of a bag recorded with ``compression_mode: message``, a file of
one with ``compression_mode: file`` (into a temporary directory). So :func:`check_bag` goes
through every file of the folder first, charging one
:class:`~pipeline.logs.mcap_stream.DecodeBudget` for the whole bag (``max_total_bytes`` is per
bag), and refuses the bag before rosbags opens it. Files are told apart by their content,
not their names: rosbags opens what ``metadata.yaml`` lists, by storage plugin, whatever the
suffix.

- MCAP (``.mcap`` storage): read with :func:`~pipeline.logs.mcap_stream.iter_records`, which
  checks every chunk's declared size, its real size, the ratio and the total;
- SQLite (``.db3`` storage): the size of every row of ``messages`` from SQL before any row
  is read (``length()`` of a blob reads none of it): each at most ``max_chunk_bytes``;
- a message that is a zstd frame (message compression), in either: decompressed with
  bounded output, and charged what it expands to;
- a zstd file (file compression): decompressed with bounded output into a temporary
  directory (at most ``max_total_bytes``, at most ``max_compression_ratio`` times its size
  past 64 MiB), then checked as above;
- ``metadata.yaml``: at most ``max_chunk_bytes``.

Files of other kinds are left alone: rosbags refuses them if the bag names them. The cost is
a second pass over the bag: rosbags decompresses it again.

A ROS 1 ``.bag`` file (format 2.0) is checked by :func:`check_rosbag1`, record by record: a
record's header and stored data at most ``max_chunk_bytes`` each (rosbags reads both whole);
a chunk's declared ``size`` charged before anything is decompressed, then the chunk
decompressed (bz2, lz4) with its output bounded by that size, so a chunk that expands to
more than it declares is refused as corrupt (rosbags would expand it whole).
"""

from __future__ import annotations

import bz2
import sqlite3
import struct
import tempfile
from contextlib import closing
from pathlib import Path
from typing import BinaryIO

import lz4.frame
import zstandard
from mcap.records import Message

from cprim.pipeline.errors import CorruptLogError, LogReadError, LogTooLargeError
from cprim.pipeline.logs.mcap_stream import DecodeBudget, DecodeLimits, iter_records

_MCAP_MAGIC = b"\x89MCAP0\r\n"
_SQLITE_MAGIC = b"SQLite format 3\x00"
_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
_BLOCK = 1 << 20
_ROSBAG1_MAGIC = b"#ROSBAG V2.0\n"
_OP_CHUNK = 0x05
_UINT32 = struct.Struct("<I")


def _expanded_size(data: bytes, limit: int, where: str) -> int:
    """What zstd ``data`` decompresses to; stops reading once past ``limit``."""
    reader = zstandard.ZstdDecompressor().stream_reader(data, read_across_frames=True)
    size = 0
    try:
        while size <= limit:
            block = reader.read(_BLOCK)
            if not block:
                break
            size += len(block)
    except zstandard.ZstdError as exc:
        raise CorruptLogError(f"{where}: a compressed message does not decompress ({exc})") from exc
    return size


def _charge_payload(data: bytes, budget: DecodeBudget, where: str) -> None:
    """A message that is a zstd frame: charge what it expands to (bounded)."""
    if data.startswith(_ZSTD_MAGIC):
        size = _expanded_size(data, budget.limits.max_chunk_bytes, where)
        budget.take(size, len(data), "a compressed message decompresses to")


def _check_mcap(path: Path, budget: DecodeBudget) -> None:
    try:
        with path.open("rb") as stream:
            for record in iter_records(stream, path.stat().st_size, str(path), budget=budget):
                if isinstance(record, Message):
                    _charge_payload(record.data, budget, str(path))
    except (LogReadError, OSError):
        raise
    except Exception as exc:  # a file cut short, a bad record: as mcap_reader says it
        raise CorruptLogError(f"{path}: corrupt MCAP file ({type(exc).__name__}: {exc})") from exc


def _check_sqlite(path: Path, budget: DecodeBudget) -> None:
    uri = f"{path.resolve().as_uri()}?mode=ro&immutable=1"  # as rosbags opens it
    try:
        with closing(sqlite3.connect(uri, uri=True)) as database:
            tables = database.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
            if "messages" not in {name for (name,) in tables}:
                return
            for (size,) in database.execute("SELECT length(data) FROM messages"):
                budget.take(int(size or 0), int(size or 0), "a message has")
            compressed = database.execute(
                "SELECT data FROM messages WHERE substr(data, 1, 4) = ?", (_ZSTD_MAGIC,)
            )
            for (data,) in compressed:
                _charge_payload(bytes(data), budget, str(path))
    except sqlite3.Error as exc:
        raise CorruptLogError(f"{path}: not a readable rosbag2 SQLite file ({exc})") from exc


def _check_compressed_file(path: Path, budget: DecodeBudget) -> None:
    """A zstd file of the bag: expand it (bounded) to a scratch file and check that."""
    expanded = DecodeBudget(str(path), budget.limits)
    compressed_bytes = path.stat().st_size
    block_bytes = min(_BLOCK, budget.limits.max_chunk_bytes)
    with tempfile.TemporaryDirectory(prefix="cprim-bag-") as scratch, path.open("rb") as source:
        inner = Path(scratch) / path.stem
        reader = zstandard.ZstdDecompressor().stream_reader(source, read_across_frames=True)
        try:
            with inner.open("wb") as out:
                while block := reader.read(block_bytes):
                    expanded.take(len(block), compressed_bytes, "a block has")
                    compressed_bytes = 0  # the whole file, charged with its first block
                    out.write(block)
        except zstandard.ZstdError as exc:
            raise CorruptLogError(f"{path}: a compressed file does not decompress ({exc})") from exc
        _check_file(inner, budget, compressed_ok=False)


def _check_file(path: Path, budget: DecodeBudget, *, compressed_ok: bool) -> None:
    with path.open("rb") as stream:
        head = stream.read(len(_SQLITE_MAGIC))
    if head.startswith(_MCAP_MAGIC):
        _check_mcap(path, budget)
    elif head.startswith(_SQLITE_MAGIC):
        _check_sqlite(path, budget)
    elif head.startswith(_ZSTD_MAGIC) and compressed_ok:
        _check_compressed_file(path, budget)


def check_bag(path: Path, limits: DecodeLimits | None = None) -> None:
    """Refuse the rosbag2 folder ``path`` if reading it would pass ``limits`` (module docstring).

    Raises
    ------
    LogTooLargeError
        A message, a chunk, a compressed file or the bag passes a limit; the message names
        the file or the bag and the limit.
    CorruptLogError
        A file that is not what its content starts as (a cut MCAP file, an SQLite file that
        cannot be read, zstd data that does not decompress).
    LogReadError
        A file cannot be read.
    """
    budget = DecodeBudget(str(path), limits, unit="bag")
    try:
        metadata_bytes = (path / "metadata.yaml").stat().st_size
        if metadata_bytes > budget.limits.max_chunk_bytes:
            raise LogTooLargeError(
                f"{path}: metadata.yaml has {metadata_bytes} bytes, more than the limit of "
                f"{budget.limits.max_chunk_bytes} bytes per chunk (max_chunk_bytes)",
                limit="max_chunk_bytes",
                limit_bytes=budget.limits.max_chunk_bytes,
            )
        for file in sorted(p for p in path.iterdir() if p.name != "metadata.yaml"):
            if file.is_file():
                _check_file(file, budget, compressed_ok=True)
    except OSError as exc:
        raise LogReadError(f"{path}: cannot read ({exc.strerror or exc})") from exc


def _header_fields(binary: bytes, where: str) -> dict[str, bytes]:
    fields: dict[str, bytes] = {}
    pos = 0
    while pos < len(binary):
        if pos + 4 > len(binary):
            raise CorruptLogError(f"{where}: a record header is cut")
        (size,) = _UINT32.unpack_from(binary, pos)
        pos += 4
        name, sep, value = binary[pos : pos + size].partition(b"=")
        if not sep or pos + size > len(binary):
            raise CorruptLogError(f"{where}: a record header field does not parse")
        fields[name.decode("latin-1")] = value
        pos += size
    return fields


def _read_exact(stream: BinaryIO, size: int, where: str) -> bytes:
    data = stream.read(size)
    if len(data) != size:
        raise CorruptLogError(f"{where}: the file is cut short in a record")
    return data


def _chunk_size(compression: str, data: bytes, declared: int, where: str) -> int:
    """What a chunk decompresses to, reading no more than one byte past ``declared``."""
    try:
        if compression == "none":
            return len(data)
        if compression == "bz2":
            return len(bz2.BZ2Decompressor().decompress(data, max_length=declared + 1))
        if compression == "lz4":
            decompressor = lz4.frame.LZ4FrameDecompressor()
            return len(decompressor.decompress(data, max_length=declared + 1))
    except (OSError, EOFError, RuntimeError, ValueError) as exc:
        raise CorruptLogError(
            f"{where}: a {compression} chunk does not decompress ({exc})"
        ) from exc
    raise CorruptLogError(f"{where}: chunk compression {compression!r} is not bz2, lz4 or none")


def check_rosbag1(path: Path, limits: DecodeLimits | None = None) -> None:
    """Refuse the ROS 1 bag ``path`` if reading it would pass ``limits`` (module docstring).

    Raises
    ------
    LogTooLargeError
        A record or a chunk passes ``max_chunk_bytes``, or the bag ``max_total_bytes`` or
        the compression ratio; the message names the bag and the limit.
    CorruptLogError
        Not a ROS 1 bag (format 2.0), cut short, or a chunk that does not decompress to
        the size it declares.
    LogReadError
        The file cannot be read.
    """
    where = str(path)
    budget = DecodeBudget(where, limits, unit="bag")
    most = budget.limits.max_chunk_bytes
    try:
        size = path.stat().st_size
        with path.open("rb") as stream:
            magic = stream.read(len(_ROSBAG1_MAGIC))
            if magic != _ROSBAG1_MAGIC:
                shown = "empty file" if not magic else f"starts with {magic[:16]!r}"
                raise CorruptLogError(f"{where}: not a ROS 1 bag of format 2.0 ({shown})")
            while stream.tell() < size:
                (header_len,) = _UINT32.unpack(_read_exact(stream, 4, where))
                budget.take(header_len, header_len, "a record header has")
                fields = _header_fields(_read_exact(stream, header_len, where), where)
                (data_len,) = _UINT32.unpack(_read_exact(stream, 4, where))
                chunk = fields.get("op") == bytes([_OP_CHUNK])
                if chunk:
                    declared = _UINT32.unpack(fields.get("size", b"")[:4].ljust(4, b"\0"))[0]
                    budget.take(declared, data_len, "a chunk declares")
                if data_len > most:
                    raise LogTooLargeError(
                        f"{where}: a record has {data_len} bytes, more than the limit of "
                        f"{most} bytes per chunk (max_chunk_bytes)",
                        limit="max_chunk_bytes",
                        limit_bytes=most,
                    )
                if not chunk:
                    if stream.seek(data_len, 1) > size:
                        raise CorruptLogError(f"{where}: the file is cut short in a record")
                    continue
                compression = fields.get("compression", b"none").decode("latin-1")
                data = _read_exact(stream, data_len, where)
                if _chunk_size(compression, data, declared, where) != declared:
                    raise CorruptLogError(
                        f"{where}: a chunk does not decompress to the {declared} bytes it declares"
                    )
    except OSError as exc:
        raise LogReadError(f"{where}: cannot read ({exc.strerror or exc})") from exc


__all__ = ["check_bag", "check_rosbag1"]
