"""rosbag2 bags made by the tests with rosbags' own Writer: plain, oversized, or a bomb.

:func:`write_bag` writes ``n`` poses and wrenches in either storage (``mcap``, ``sqlite3``)
and any of rosbags' compression modes (``none``, ``message``, ``file``, and for MCAP
``storage``: zstd chunks); ``big_bytes`` adds one wrench whose frame id makes it that long.
:func:`plant_message_bomb` then replaces the first row of a ``message``-compressed SQLite bag
by a zstd frame that expands to ``expanded_bytes`` of zeros, compressed as a stream (the
test never holds the expanded data).
"""

from __future__ import annotations

import sqlite3
from contextlib import closing
from pathlib import Path

import numpy as np
import zstandard
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2 import Writer as BagWriter

from cprim.pipeline.logs import ros2

T0_NS = 1_700_000_000_000_000_000
STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
MODES = {
    "none": CompressionMode.NONE,
    "message": CompressionMode.MESSAGE,
    "file": CompressionMode.FILE,
    "storage": CompressionMode.STORAGE,
}
_ZEROS = b"\x00" * (1 << 20)
_QUATERNION = np.array([0.0, 0.0, 0.0, 1.0])


def write_bag(
    path: Path, *, storage: str = "mcap", mode: str = "none", n: int = 200, big_bytes: int = 0
) -> Path:
    """Write the bag (module docstring); return ``path``."""
    store = ros2.typestore()
    writer = BagWriter(path, version=9, storage_plugin=STORAGES[storage])
    writer.set_compression(MODES[mode], CompressionFormat.ZSTD)
    with writer:
        pose = writer.add_connection("/tcp_pose", ros2.POSE_STAMPED, typestore=store)
        wrench = writer.add_connection("/ft_sensor/wrench", ros2.WRENCH_STAMPED, typestore=store)
        for k in range(n):
            t_ns = T0_NS + k * 10_000_000
            position = np.array([0.4, 0.001 * k, 0.3])
            force = np.array([0.0, 0.0, -2.0 - 0.01 * k])
            writer.write(
                pose, t_ns, ros2.serialize_pose_stamped(t_ns, "base", position, _QUATERNION)
            )
            writer.write(
                wrench, t_ns, ros2.serialize_wrench_stamped(t_ns, "base", force, np.zeros(3))
            )
        if big_bytes:
            t_ns = T0_NS + n * 10_000_000
            payload = ros2.serialize_wrench_stamped(t_ns, "x" * big_bytes, np.zeros(3), np.zeros(3))
            writer.write(wrench, t_ns, payload)
    return path


def zstd_zeros(expanded_bytes: int) -> bytes:
    """One zstd frame of ``expanded_bytes`` zeros, compressed block by block."""
    compressor = zstandard.ZstdCompressor(level=3).compressobj()
    parts, left = [], expanded_bytes
    while left > 0:
        block = _ZEROS[: min(left, len(_ZEROS))]
        parts.append(compressor.compress(block))
        left -= len(block)
    parts.append(compressor.flush())
    return b"".join(parts)


def plant_message_bomb(bag: Path, expanded_bytes: int) -> Path:
    """Make the first message of a ``message``-compressed SQLite bag a bomb; return ``bag``."""
    (database,) = bag.glob("*.db3")
    with closing(sqlite3.connect(database)) as connection:
        connection.execute(
            "UPDATE messages SET data = ? WHERE id = (SELECT min(id) FROM messages)",
            (zstd_zeros(expanded_bytes),),
        )
        connection.commit()
    return bag
