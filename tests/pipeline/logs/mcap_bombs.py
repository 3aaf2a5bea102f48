"""Decompression bombs: MCAP files whose zstd chunks expand far beyond their size.

Made by the tests (never stored): one top-level WrenchStamped schema and channel, then
``chunks`` zstd chunks, each holding one message of ``actual_bytes`` zero bytes, compressed as
a stream (the writer never holds the expanded data), each declaring ``declared_bytes`` as its
``uncompressed_size`` (by default the truth).
"""

from __future__ import annotations

import struct
from pathlib import Path

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Schema

MAGIC = b"\x89MCAP0\r\n"
_BLOCK = b"\x00" * (1 << 20)
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log, publish


def _compressed_message(actual_bytes: int) -> tuple[bytes, int]:
    payload = actual_bytes - _MESSAGE_HEAD.size
    compressor = zstandard.ZstdCompressor(level=3).compressobj()
    parts = [compressor.compress(_MESSAGE_HEAD.pack(0x05, 22 + payload, 1, 0, 1, 1))]
    left = payload
    while left > 0:
        block = _BLOCK[: min(left, len(_BLOCK))]
        parts.append(compressor.compress(block))
        left -= len(block)
    parts.append(compressor.flush())
    return b"".join(parts), actual_bytes


def write_bomb(
    path: Path, *, actual_bytes: int, declared_bytes: int | None = None, chunks: int = 1
) -> Path:
    """Write the bomb (module docstring); return ``path``."""
    data, size = _compressed_message(actual_bytes)
    builder = RecordBuilder()
    Header(profile="ros2", library="cprim-test-bomb").write(builder)
    Schema(id=1, name="geometry_msgs/msg/WrenchStamped", encoding="ros2msg", data=b"").write(
        builder
    )
    Channel(id=1, topic="/bomb/wrench", message_encoding="cdr", schema_id=1, metadata={}).write(
        builder
    )
    for _ in range(chunks):
        Chunk(
            compression="zstd",
            data=data,
            message_start_time=1,
            message_end_time=1,
            uncompressed_crc=0,
            uncompressed_size=size if declared_bytes is None else declared_bytes,
        ).write(builder)
    DataEnd(data_section_crc=0).write(builder)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(builder)
    path.write_bytes(MAGIC + builder.end() + MAGIC)
    return path
