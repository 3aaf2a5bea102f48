"""ROS 2 message types used in the logs: names, MCAP schema text and CDR (de)serialisation.

Only two message types carry a demonstration: ``geometry_msgs/msg/WrenchStamped`` (the
force/torque sensor) and ``geometry_msgs/msg/PoseStamped`` (the tool pose). Both are
(de)serialised with rosbags' typestore; the typestore is built on first use, not at import.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from cprim.pipeline.errors import CorruptLogError
from cprim.schemas import msg
from cprim.schemas.arrays import FloatArray, IntArray

#: ROS 2 type name of the force/torque stream.
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
#: ROS 2 type name of the tool-pose stream.
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
#: ROS 2 type name of the transforms of ``/tf`` and ``/tf_static``.
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
#: TF message types, ROS 2's and the ROS 1 ``tf`` package's, as rosbags names them.
TF_TYPES = (TF_MESSAGE, "tf/msg/tfMessage")
#: ROS 2 type name of the teach events (the project's own type, ``schemas/msg``).
TEACH_EVENT = msg.TEACH_EVENT
#: ROS 2 type name of the executor's commands to a robot (the project's own type).
IMPEDANCE_COMMAND = msg.IMPEDANCE_COMMAND
#: ROS 2 type name of version 2 of the commands (a pose set-point, 6x6 gains).
IMPEDANCE_COMMAND_V2 = msg.IMPEDANCE_COMMAND_V2
#: MCAP schema encoding of ROS 2 ``.msg`` text (MCAP well-known encodings).
SCHEMA_ENCODING = "ros2msg"
#: MCAP message encoding of ROS 2 messages.
MESSAGE_ENCODING = "cdr"

_NS_PER_S = 1_000_000_000
_INT32_MIN = -(2**31)
_INT32_MAX = 2**31 - 1


@functools.cache
def typestore() -> Any:
    """Return the rosbags typestore of ROS 2 Humble plus the project's types (built once)."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(msg.definition("TeachEvent"), TEACH_EVENT))
    store.register(get_types_from_msg(msg.definition("ImpedanceCommand"), IMPEDANCE_COMMAND))
    store.register(get_types_from_msg(msg.definition("ImpedanceCommandV2"), IMPEDANCE_COMMAND_V2))
    return store


@functools.cache
def msgdef(msgtype: str) -> str:
    """Return the full ``ros2msg`` schema text of ``msgtype`` (with its dependencies)."""
    text, _md5 = typestore().generate_msgdef(msgtype, ros_version=2)
    return str(text)


def split_stamp_ns(t_ns: int) -> tuple[int, int]:
    """Split a time in nanoseconds into a ROS ``builtin_interfaces/Time`` (sec, nanosec).

    Raises
    ------
    ValueError
        If the seconds do not fit the message's int32 field.
    """
    sec, nanosec = divmod(int(t_ns), _NS_PER_S)
    if not _INT32_MIN <= sec <= _INT32_MAX:
        raise ValueError(f"time {t_ns} ns does not fit a ROS 2 stamp (int32 seconds)")
    return sec, nanosec


def _header(t_ns: int, frame_id: str) -> Any:
    types = typestore().types
    sec, nanosec = split_stamp_ns(t_ns)
    return types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame_id
    )


def serialize_wrench_stamped(
    t_ns: int, frame_id: str, force_n: FloatArray, torque_nm: FloatArray
) -> bytes:
    """Serialise one ``WrenchStamped`` to CDR (with the 4-byte encapsulation header).

    Parameters
    ----------
    t_ns
        Header stamp, nanoseconds.
    frame_id
        Header frame id.
    force_n, torque_nm
        Shape (3,): force in newtons and torque in newton-metres.
    """
    types = typestore().types
    vector3 = types["geometry_msgs/msg/Vector3"]
    wrench = types["geometry_msgs/msg/Wrench"](
        force=vector3(*(float(v) for v in force_n)),
        torque=vector3(*(float(v) for v in torque_nm)),
    )
    message = types[WRENCH_STAMPED](header=_header(t_ns, frame_id), wrench=wrench)
    return bytes(typestore().serialize_cdr(message, WRENCH_STAMPED))


def serialize_pose_stamped(
    t_ns: int, frame_id: str, position_m: FloatArray, orientation_xyzw: FloatArray
) -> bytes:
    """Serialise one ``PoseStamped`` to CDR (with the 4-byte encapsulation header).

    Parameters
    ----------
    t_ns
        Header stamp, nanoseconds.
    frame_id
        Header frame id.
    position_m
        Shape (3,): tool position in metres.
    orientation_xyzw
        Shape (4,): unit quaternion (x, y, z, w).
    """
    types = typestore().types
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](*(float(v) for v in position_m)),
        orientation=types["geometry_msgs/msg/Quaternion"](*(float(v) for v in orientation_xyzw)),
    )
    message = types[POSE_STAMPED](header=_header(t_ns, frame_id), pose=pose)
    return bytes(typestore().serialize_cdr(message, POSE_STAMPED))


@dataclass(frozen=True)
class StampedBatch:
    """The decoded content of N stamped messages of one channel.

    Attributes
    ----------
    stamp_ns
        Shape (N,), int64: header stamps in nanoseconds (``sec * 1e9 + nanosec``).
    frame_ids
        Length N: the header frame ids.
    values
        Shape (N, K), float64: for ``WrenchStamped`` K = 6 (force in N, torque in N m);
        for ``PoseStamped`` K = 7 (position in m, orientation x, y, z, w).
    """

    stamp_ns: IntArray
    frame_ids: list[str]
    values: FloatArray


def _wrench_row(message: Any) -> tuple[float, ...]:
    force, torque = message.wrench.force, message.wrench.torque
    return (force.x, force.y, force.z, torque.x, torque.y, torque.z)


def _pose_row(message: Any) -> tuple[float, ...]:
    position, orientation = message.pose.position, message.pose.orientation
    return (
        position.x,
        position.y,
        position.z,
        orientation.x,
        orientation.y,
        orientation.z,
        orientation.w,
    )


_ROW_OF = {WRENCH_STAMPED: (_wrench_row, 6), POSE_STAMPED: (_pose_row, 7)}


def stamped_from_messages(messages: Iterable[Any], msgtype: str) -> StampedBatch:
    """Arrays of decoded ``WrenchStamped`` or ``PoseStamped`` messages (ROS 1 or ROS 2).

    Parameters
    ----------
    messages
        Length N: message objects of any typestore with the ROS fields (``header.stamp``
        ``sec``/``nanosec``, ``header.frame_id``, ``wrench`` or ``pose``).
    msgtype
        :data:`WRENCH_STAMPED` or :data:`POSE_STAMPED`.

    Raises
    ------
    CorruptLogError
        If a message lacks a field; the message names its index (0-based).
    """
    row_of, width = _ROW_OF[msgtype]
    sec: list[int] = []
    nanosec: list[int] = []
    frame_ids: list[str] = []
    rows: list[tuple[float, ...]] = []
    for index, message in enumerate(messages):
        try:
            stamp = message.header.stamp
            sec.append(stamp.sec)
            nanosec.append(stamp.nanosec)
            frame_ids.append(message.header.frame_id)
            rows.append(row_of(message))
        except AttributeError as exc:
            raise CorruptLogError(f"message {index}: not a valid {msgtype} ({exc})") from exc
    stamp_ns = np.asarray(sec, dtype=np.int64) * _NS_PER_S + np.asarray(nanosec, dtype=np.int64)
    values = np.asarray(rows, dtype=np.float64).reshape(len(rows), width)
    return StampedBatch(stamp_ns=stamp_ns, frame_ids=frame_ids, values=values)


def deserialize_all(payloads: Sequence[bytes], msgtype: str) -> list[Any]:
    """Deserialise CDR payloads of ``msgtype`` with the project's typestore.

    Raises
    ------
    CorruptLogError
        If a payload does not decode; the message names the message index (0-based).
    """
    deserialize = typestore().deserialize_cdr
    messages: list[Any] = []
    for index, payload in enumerate(payloads):
        try:
            messages.append(deserialize(payload, msgtype))
        except Exception as exc:
            raise CorruptLogError(f"message {index}: not a valid {msgtype} ({exc})") from exc
    return messages


def decode_stamped(payloads: Sequence[bytes], msgtype: str) -> StampedBatch:
    """Decode CDR payloads of ``WrenchStamped`` or ``PoseStamped`` into arrays.

    Parameters
    ----------
    payloads
        Length N: CDR payloads, each with its encapsulation header.
    msgtype
        :data:`WRENCH_STAMPED` or :data:`POSE_STAMPED`.

    Raises
    ------
    CorruptLogError
        If a payload does not decode; the message names the message index (0-based).
    """
    return stamped_from_messages(deserialize_all(payloads, msgtype), msgtype)


def with_log_times(
    where: str, batch: StampedBatch, log_time_ns: Sequence[int], warnings: list[str], clock: str
) -> StampedBatch:
    """``batch``, with the container's times if every header stamp is zero (and a warning)."""
    if batch.stamp_ns.size and not batch.stamp_ns.any():
        warnings.append(f"{where}: every header stamp is zero; using {clock}")
        stamps = np.asarray(log_time_ns, dtype=np.int64)
        return StampedBatch(stamp_ns=stamps, frame_ids=batch.frame_ids, values=batch.values)
    return batch


def decode_topic(
    where: str,
    payloads: Sequence[bytes],
    msgtype: str,
    log_time_ns: Sequence[int],
    *,
    warnings: list[str],
    clock: str,
) -> StampedBatch:
    """Decode one topic of a log; use the container's times if every header stamp is zero.

    Parameters
    ----------
    where
        ``"<file>: topic <name>"``, the start of every message.
    payloads, msgtype
        As for :func:`decode_stamped`.
    log_time_ns
        The container's receive time of each payload, nanoseconds.
    warnings
        Appended to when the container's times are used.
    clock
        Name of those times in the warning (``"MCAP log times"``, ``"bag times"``).

    Raises
    ------
    CorruptLogError
        A payload does not decode; the message starts with ``where``.
    """
    try:
        batch = decode_stamped(payloads, msgtype)
    except CorruptLogError as exc:
        raise CorruptLogError(f"{where}: {exc}") from exc.__cause__
    return with_log_times(where, batch, log_time_ns, warnings, clock)
