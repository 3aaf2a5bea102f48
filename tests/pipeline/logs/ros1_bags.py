"""ROS 1 bags made by the tests with rosbags' own ROS 1 Writer (Noetic definitions).

:func:`write_ros1_bag` writes ``n`` samples of a tool moving along y, a pose on
``/tcp_pose`` (or none), one or two ``WrenchStamped`` topics in the frame ``wrench_frame``,
and optionally the TF tree ``base_link -> link_1`` (moving, on ``/tf``) and
``link_1 -> tool0`` (fixed, on ``/tf_static``), with chunks compressed by ``compression``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

T0_NS = 1_700_000_000_000_000_000
STEP_NS = 10_000_000
#: The fixed link_1 -> tool0 offset of the TF tree, m.
TOOL_OFFSET_M = (0.1, 0.0, 0.0)
#: The orientation of every pose: 90 degrees about z (x, y, z, w).
QUARTER_TURN_Z = (0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5))


def _store():
    store = get_typestore(Stores.ROS1_NOETIC)  # Noetic's store has no tf2_msgs: add it
    tf = get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
    store.register(tf)
    return store


def _header(store, t_ns: int, frame: str, seq: int):
    types = store.types
    stamp = types["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    return types["std_msgs/msg/Header"](seq=seq, stamp=stamp, frame_id=frame)


def position(k: int) -> np.ndarray:
    """The tool's position at sample ``k`` (base frame), m."""
    return np.array([0.4, 0.001 * k, 0.3])


def write_ros1_bag(
    path: Path,
    *,
    n: int = 200,
    wrench_frame: str = "link_ft",
    wrench_topics: tuple[str, ...] = ("/ft_sensor/wrench",),
    with_pose: bool = True,
    with_tf: bool = False,
    compression: str | None = None,
    force_n: tuple[float, float, float] = (1.0, 0.0, -2.0),
) -> Path:
    """Write the bag (module docstring); return ``path``."""
    store = _store()
    types = store.types
    writer = Writer(path)
    if compression is not None:
        writer.set_compression(getattr(Writer.CompressionFormat, compression.upper()))
    with writer:
        pose = (
            writer.add_connection("/tcp_pose", "geometry_msgs/msg/PoseStamped", typestore=store)
            if with_pose
            else None
        )
        wrenches = [
            writer.add_connection(topic, "geometry_msgs/msg/WrenchStamped", typestore=store)
            for topic in wrench_topics
        ]
        tf = tf_static = None
        if with_tf:
            tf = writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=store)
            tf_static = writer.add_connection(
                "/tf_static", "tf2_msgs/msg/TFMessage", typestore=store
            )
            fixed = _transform(store, T0_NS, "link_1", "tool0", TOOL_OFFSET_M, (0, 0, 0, 1))
            message = types["tf2_msgs/msg/TFMessage"](transforms=[fixed])
            writer.write(tf_static, T0_NS, store.serialize_ros1(message, "tf2_msgs/msg/TFMessage"))
        vector = types["geometry_msgs/msg/Vector3"]
        for k in range(n):
            t_ns = T0_NS + k * STEP_NS
            if pose is not None:
                point = types["geometry_msgs/msg/Point"](*position(k))
                quaternion = types["geometry_msgs/msg/Quaternion"](*QUARTER_TURN_Z)
                message = types["geometry_msgs/msg/PoseStamped"](
                    header=_header(store, t_ns, "base", k),
                    pose=types["geometry_msgs/msg/Pose"](position=point, orientation=quaternion),
                )
                writer.write(pose, t_ns, store.serialize_ros1(message, message.__msgtype__))
            if tf is not None:
                moving = _transform(
                    store, t_ns, "/base_link", "link_1", position(k), QUARTER_TURN_Z
                )
                message = types["tf2_msgs/msg/TFMessage"](transforms=[moving])
                writer.write(tf, t_ns, store.serialize_ros1(message, "tf2_msgs/msg/TFMessage"))
            for index, connection in enumerate(wrenches):
                wrench = types["geometry_msgs/msg/Wrench"](
                    force=vector(force_n[0] + index, force_n[1], force_n[2] - 0.01 * k),
                    torque=vector(0.0, 0.0, 0.0),
                )
                message = types["geometry_msgs/msg/WrenchStamped"](
                    header=_header(store, t_ns + 1_000_000, wrench_frame, k), wrench=wrench
                )
                writer.write(
                    connection, t_ns + 1_000_000, store.serialize_ros1(message, message.__msgtype__)
                )
    return path


def _transform(store, t_ns, parent, child, xyz, xyzw):  # noqa: PLR0917
    types = store.types
    return types["geometry_msgs/msg/TransformStamped"](
        header=_header(store, t_ns, parent, 0),
        child_frame_id=child,
        transform=types["geometry_msgs/msg/Transform"](
            translation=types["geometry_msgs/msg/Vector3"](*map(float, xyz)),
            rotation=types["geometry_msgs/msg/Quaternion"](*map(float, xyzw)),
        ),
    )
