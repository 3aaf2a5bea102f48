"""Write a ``Demonstration`` as a ROS 2 MCAP file (WrenchStamped + PoseStamped, CDR).

The files follow docs/contracts.md#the-mcap-profile: ``ros2`` profile, ``ros2msg`` schemas with
the full message definition, ``cdr`` channels with ``offered_qos_profiles`` metadata, one
``cprim`` metadata record, chunk and message indexes. They read back with
``mcap.reader.make_reader``, ``rosbags.highlevel.AnyReader`` and :func:`read_demonstration`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from mcap.writer import CompressionType, IndexType, Writer

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.logs import ros2
from cprim.schemas.demonstration import Demonstration

Compression = Literal["zstd", "lz4", "none"]

_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
_IDENTITY_XYZW = np.array([0.0, 0.0, 0.0, 1.0])


def _check_stamps(path: Path, demo: Demonstration) -> None:
    for name, t_ns in (("pose_t_ns", demo.pose_t_ns), ("wrench_t_ns", demo.wrench_t_ns)):
        if int(t_ns[0]) < 0:
            raise InvalidDemonstrationError(
                f"{path}: {name}: MCAP log times cannot be negative ({int(t_ns[0])} ns)"
            )
        try:
            ros2.split_stamp_ns(int(t_ns[-1]))
        except ValueError as exc:
            raise InvalidDemonstrationError(f"{path}: {name}: {exc}") from None


def write_demonstration_mcap(
    path: str | Path,
    demo: Demonstration,
    *,
    wrench_topic: str = "/ft_sensor/wrench",
    pose_topic: str = "/tcp_pose",
    robot: str = "sim",
    wrench_frame_id: str | None = None,
    compression: Compression = "zstd",
    chunk_size: int = 1024 * 1024,
) -> Path:
    """Write ``demo`` to ``path`` as a ROS 2 MCAP file; return the path.

    Parameters
    ----------
    path
        The file to create (overwritten if it exists).
    demo
        The demonstration. A missing orientation is written as identity (0, 0, 0, 1), a
        missing torque as zeros; both streams get ``demo.frame_id`` as header frame (the
        wrench ``wrench_frame_id`` if given).
    wrench_topic, pose_topic
        Topics of the ``WrenchStamped`` and ``PoseStamped`` channels.
    robot
        Stored in the ``cprim`` metadata record.
    wrench_frame_id
        The wrench headers' frame, where it is not ``demo.frame_id`` (a sensor frame the
        wrench was never rotated out of: ``cprim import`` keeps it); default ``demo.frame_id``.
    compression
        Chunk compression: ``"zstd"``, ``"lz4"`` or ``"none"``.
    chunk_size
        Target uncompressed chunk size in bytes.

    Returns
    -------
    Path
        ``path`` as a ``Path``.

    Raises
    ------
    InvalidDemonstrationError
        If a timestamp is negative (MCAP log times are unsigned) or beyond a ROS 2 stamp.
    """
    out = Path(path)
    _check_stamps(out, demo)
    n_pose, n_wrench = len(demo.pose_t_ns), len(demo.wrench_t_ns)
    orientation = demo.orientation_xyzw
    if orientation is None:
        orientation = np.broadcast_to(_IDENTITY_XYZW, (n_pose, 4))
    torque = demo.torque_nm if demo.torque_nm is not None else np.zeros((n_wrench, 3))
    wrench_frame = wrench_frame_id or demo.frame_id

    # Both streams merged in time order; on equal stamps pose comes first (stable sort).
    stamps = np.concatenate([demo.pose_t_ns, demo.wrench_t_ns])
    order = np.argsort(stamps, kind="stable")

    with out.open("wb") as stream:
        writer = Writer(
            stream,
            chunk_size=chunk_size,
            compression=_COMPRESSION[compression],
            index_types=IndexType.CHUNK | IndexType.MESSAGE | IndexType.METADATA,
            enable_data_crcs=True,
        )
        writer.start(profile="ros2", library="compliant-primitives")
        writer.add_metadata("cprim", {"robot": robot, "recorder": "compliant-primitives"})
        channel_ids: dict[str, int] = {}
        for msgtype, topic in (
            (ros2.POSE_STAMPED, pose_topic),
            (ros2.WRENCH_STAMPED, wrench_topic),
        ):
            schema_id = writer.register_schema(
                name=msgtype,
                encoding=ros2.SCHEMA_ENCODING,
                data=ros2.msgdef(msgtype).encode(),
            )
            channel_ids[msgtype] = writer.register_channel(
                topic=topic,
                message_encoding=ros2.MESSAGE_ENCODING,
                schema_id=schema_id,
                metadata={"offered_qos_profiles": ""},
            )
        pose_id, wrench_id = channel_ids[ros2.POSE_STAMPED], channel_ids[ros2.WRENCH_STAMPED]
        for merged in order.tolist():
            t_ns = int(stamps[merged])
            if merged < n_pose:
                index, channel_id = merged, pose_id
                data = ros2.serialize_pose_stamped(
                    t_ns, demo.frame_id, demo.position_m[index], orientation[index]
                )
            else:
                index, channel_id = merged - n_pose, wrench_id
                data = ros2.serialize_wrench_stamped(
                    t_ns, wrench_frame, demo.force_n[index], torque[index]
                )
            writer.add_message(
                channel_id=channel_id,
                log_time=t_ns,
                data=data,
                publish_time=t_ns,
                sequence=index,
            )
        writer.finish()  # type: ignore[no-untyped-call]
    return out
