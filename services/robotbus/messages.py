"""CDR messages of the robot bus: state, teach events and the executor's commands.

State is the two streams a robot publishes anyway (``WrenchStamped`` of the F/T sensor,
``PoseStamped`` of the tool), serialised as in the logs (:mod:`pipeline.logs.ros2`). The
executor's command is ``cprim_msgs/msg/ImpedanceCommand`` (``schemas/msg``): a mode, the
set-point ``x*`` and the full 3x3 stiffness ``K`` and damping ``D``, row-major, base frame.
Version 2, ``cprim_msgs/msg/ImpedanceCommandV2``, carries a pose set-point, the reference
point and 6x6 ``K`` and ``D`` (:class:`ImpedanceCommandV2`); its ``version`` byte sits where
version 1 has ``mode``, so :func:`deserialize_command` refuses it (unknown mode 2), and
:func:`command_version` tells the two apart from the bytes. Every decoder raises
:class:`~services.robotbus.errors.BadMessageError` with one line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from cprim.pipeline.errors import CorruptLogError
from cprim.pipeline.logs import ros2
from cprim.services.robotbus.errors import BadMessageError

_NS_PER_S = 1_000_000_000
#: The ``version`` of every ``ImpedanceCommandV2`` (the message's ``VERSION``).
COMMAND_V2 = 2
#: How far a set-point orientation may be off unit norm (as :mod:`.pose_law`).
QUATERNION_NORM_TOLERANCE = 1e-3


class CommandMode(IntEnum):
    """What the robot does with a command (the message's ``MODE_*`` constants)."""

    HOLD = 0
    IMPEDANCE = 1


@dataclass(frozen=True)
class ImpedanceCommand:
    """One command of the executor to a robot's controller.

    Attributes
    ----------
    stamp_ns
        When the executor sent it, nanoseconds (the robot's clock, as the state's stamps).
    frame_id
        The base frame the vectors and matrices are in.
    mode
        HOLD (stop following and hold the tool still) or IMPEDANCE (follow the set-point).
    setpoint_m
        ``x*``, metres.
    stiffness_n_m, damping_n_s_m
        ``K`` (N/m) and ``D`` (N s/m), 9 values each, row-major.
    execution_id
        The run the command belongs to (empty for none).
    """

    stamp_ns: int
    frame_id: str
    mode: CommandMode
    setpoint_m: tuple[float, float, float]
    stiffness_n_m: tuple[float, ...]
    damping_n_s_m: tuple[float, ...]
    execution_id: str = ""


@dataclass(frozen=True)
class ImpedanceCommandV2:
    """One 6-D command (``ImpedanceCommandV2``) of the executor to a robot's controller.

    Attributes
    ----------
    stamp_ns, frame_id, mode, execution_id
        As :class:`ImpedanceCommand`.
    setpoint_m, setpoint_xyzw
        The set-point pose of the reference point: position ``x*`` (m) and orientation
        ``q*`` (unit, ``x, y, z, w``), base frame.
    reference_point_m
        The reference point (centre of compliance) in the tool frame, metres: where the
        robot applies the wrench and whose pose the set-point is.
    stiffness, damping
        ``K`` and ``D``, 36 values each, 6x6 row-major over ``(x, y, z, rx, ry, rz)``:
        N/m, N m/rad (and N/rad, N m/m off the diagonal blocks); N s/m, N m s/rad.
    """

    stamp_ns: int
    frame_id: str
    mode: CommandMode
    setpoint_m: tuple[float, float, float]
    setpoint_xyzw: tuple[float, float, float, float]
    reference_point_m: tuple[float, float, float]
    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    execution_id: str = ""


@dataclass(frozen=True)
class StateSample:
    """One decoded state message (a wrench or a pose).

    Attributes
    ----------
    stamp_ns
        Header stamp, nanoseconds.
    frame_id
        Header frame id.
    values
        ``(fx, fy, fz, tx, ty, tz)`` of a wrench (N, N m); ``(x, y, z, qx, qy, qz, qw)`` of a
        pose (m, unit quaternion).
    """

    stamp_ns: int
    frame_id: str
    values: tuple[float, ...]


def _header(stamp_ns: int, frame_id: str) -> Any:
    types = ros2.typestore().types
    sec, nanosec = ros2.split_stamp_ns(stamp_ns)
    stamp = types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    return types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def _stamp_ns(message: Any) -> int:
    return int(message.header.stamp.sec) * _NS_PER_S + int(message.header.stamp.nanosec)


def serialize_command(command: ImpedanceCommand) -> bytes:
    """The command as CDR (with the encapsulation header)."""
    types = ros2.typestore().types
    point = types["geometry_msgs/msg/Point"](*(float(v) for v in command.setpoint_m))
    message = types[ros2.IMPEDANCE_COMMAND](
        header=_header(command.stamp_ns, command.frame_id),
        mode=int(command.mode),
        setpoint=point,
        stiffness=np.asarray(command.stiffness_n_m, dtype=np.float64).reshape(9),
        damping=np.asarray(command.damping_n_s_m, dtype=np.float64).reshape(9),
        execution_id=command.execution_id,
    )
    return bytes(ros2.typestore().serialize_cdr(message, ros2.IMPEDANCE_COMMAND))


def deserialize_command(payload: bytes) -> ImpedanceCommand:
    """Decode and check a command.

    Raises
    ------
    BadMessageError
        If it does not decode, has an unknown mode, or a value that is not finite.
    """
    try:
        message = ros2.typestore().deserialize_cdr(payload, ros2.IMPEDANCE_COMMAND)
    except Exception as exc:  # noqa: BLE001 - rosbags raises many kinds on bad bytes
        raise BadMessageError(f"not a valid {ros2.IMPEDANCE_COMMAND} ({exc})") from None
    try:
        mode = CommandMode(int(message.mode))
    except ValueError:
        raise BadMessageError(f"{ros2.IMPEDANCE_COMMAND}: unknown mode {message.mode}") from None
    point = message.setpoint
    setpoint = (float(point.x), float(point.y), float(point.z))
    stiffness = tuple(float(v) for v in message.stiffness)
    damping = tuple(float(v) for v in message.damping)
    if not all(math.isfinite(v) for v in (*setpoint, *stiffness, *damping)):
        raise BadMessageError(f"{ros2.IMPEDANCE_COMMAND}: a set-point or gain is not finite")
    return ImpedanceCommand(
        stamp_ns=_stamp_ns(message),
        frame_id=str(message.header.frame_id),
        mode=mode,
        setpoint_m=setpoint,
        stiffness_n_m=stiffness,
        damping_n_s_m=damping,
        execution_id=str(message.execution_id),
    )


def serialize_command_v2(command: ImpedanceCommandV2) -> bytes:
    """The 6-D command as CDR (with the encapsulation header)."""
    types = ros2.typestore().types
    x, y, z = (float(v) for v in command.setpoint_m)
    qx, qy, qz, qw = (float(v) for v in command.setpoint_xyzw)
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x, y, z),
        orientation=types["geometry_msgs/msg/Quaternion"](qx, qy, qz, qw),
    )
    message = types[ros2.IMPEDANCE_COMMAND_V2](
        header=_header(command.stamp_ns, command.frame_id),
        version=COMMAND_V2,
        mode=int(command.mode),
        setpoint=pose,
        reference_point=types["geometry_msgs/msg/Point"](
            *(float(v) for v in command.reference_point_m)
        ),
        stiffness=np.asarray(command.stiffness, dtype=np.float64).reshape(36),
        damping=np.asarray(command.damping, dtype=np.float64).reshape(36),
        execution_id=command.execution_id,
    )
    return bytes(ros2.typestore().serialize_cdr(message, ros2.IMPEDANCE_COMMAND_V2))


def deserialize_command_v2(payload: bytes) -> ImpedanceCommandV2:
    """Decode and check a 6-D command.

    Raises
    ------
    BadMessageError
        If it does not decode, is not of version 2, has an unknown mode, a value that is
        not finite, or a set-point orientation that is not a unit quaternion.
    """
    name = ros2.IMPEDANCE_COMMAND_V2
    version = command_version(payload)
    if version != COMMAND_V2:
        raise BadMessageError(f"{name}: version {version}, not {COMMAND_V2} (a version-1 command?)")
    try:
        message = ros2.typestore().deserialize_cdr(payload, name)
    except Exception as exc:  # noqa: BLE001 - rosbags raises many kinds on bad bytes
        raise BadMessageError(f"not a valid {name} ({exc})") from None
    try:
        mode = CommandMode(int(message.mode))
    except ValueError:
        raise BadMessageError(f"{name}: unknown mode {message.mode}") from None
    position, orientation = message.setpoint.position, message.setpoint.orientation
    setpoint = (float(position.x), float(position.y), float(position.z))
    xyzw = (float(orientation.x), float(orientation.y), float(orientation.z), float(orientation.w))
    point = message.reference_point
    reference = (float(point.x), float(point.y), float(point.z))
    stiffness = tuple(float(v) for v in message.stiffness)
    damping = tuple(float(v) for v in message.damping)
    if not all(math.isfinite(v) for v in (*setpoint, *xyzw, *reference, *stiffness, *damping)):
        raise BadMessageError(f"{name}: a set-point, reference point or gain is not finite")
    norm = math.sqrt(sum(v * v for v in xyzw))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise BadMessageError(
            f"{name}: setpoint.orientation has norm {norm:.6g}, not a unit quaternion"
        )
    return ImpedanceCommandV2(
        stamp_ns=_stamp_ns(message),
        frame_id=str(message.header.frame_id),
        mode=mode,
        setpoint_m=setpoint,
        setpoint_xyzw=xyzw,
        reference_point_m=reference,
        stiffness=stiffness,
        damping=damping,
        execution_id=str(message.execution_id),
    )


def command_version(payload: bytes) -> int:
    """Which version of ``ImpedanceCommand`` the CDR bytes are: 1 or 2, from the bytes alone.

    The byte after the header is version 1's ``mode`` (0 or 1) and version 2's ``version``
    (2). A robot that subscribes to both types on ``impedance/command`` decodes with
    :func:`deserialize_command` or :func:`deserialize_command_v2` by it.

    Raises
    ------
    BadMessageError
        If the bytes are too short for a header, or the byte is neither.
    """
    name = ros2.IMPEDANCE_COMMAND
    if len(payload) < 4 + 12 or payload[0] != 0 or payload[1] not in (0, 1):
        raise BadMessageError(f"{name}: not a CDR message (no encapsulation header)")
    little = payload[1] == 1
    # the frame_id's length (with its NUL) after the stamp's two 32-bit integers
    length = int.from_bytes(payload[4 + 8 : 4 + 12], "little" if little else "big")
    at = 4 + 12 + length
    if at >= len(payload):
        raise BadMessageError(f"{name}: ends inside its header ({len(payload)} bytes)")
    value = payload[at]
    if value in (CommandMode.HOLD, CommandMode.IMPEDANCE):
        return 1
    if value == COMMAND_V2:
        return COMMAND_V2
    raise BadMessageError(f"{name}: byte {value} after the header is no known mode or version")


def _decode_state(payload: bytes, msgtype: str) -> StateSample:
    try:
        batch = ros2.decode_stamped([payload], msgtype)
    except CorruptLogError as exc:
        raise BadMessageError(str(exc).removeprefix("message 0: ")) from None
    values = tuple(float(v) for v in batch.values[0])
    if not all(math.isfinite(v) for v in values):
        raise BadMessageError(f"{msgtype}: a value is not finite")
    return StateSample(int(batch.stamp_ns[0]), batch.frame_ids[0], values)


def decode_wrench(payload: bytes) -> StateSample:
    """Decode a ``WrenchStamped``: force (N) and torque (N m).

    Raises
    ------
    BadMessageError
        If it does not decode or a value is not finite.
    """
    return _decode_state(payload, ros2.WRENCH_STAMPED)


def decode_pose(payload: bytes) -> StateSample:
    """Decode a ``PoseStamped``: position (m) and orientation (x, y, z, w).

    Raises
    ------
    BadMessageError
        If it does not decode or a value is not finite.
    """
    return _decode_state(payload, ros2.POSE_STAMPED)


def serialize_teach_event(stamp_ns: int, frame_id: str, event: str, label: str) -> bytes:
    """A ``cprim_msgs/msg/TeachEvent`` (``event``: start, stop or discard) as CDR."""
    message = ros2.typestore().types[ros2.TEACH_EVENT](
        header=_header(stamp_ns, frame_id), event=event, label=label
    )
    return bytes(ros2.typestore().serialize_cdr(message, ros2.TEACH_EVENT))


__all__ = [
    "COMMAND_V2",
    "CommandMode",
    "ImpedanceCommand",
    "ImpedanceCommandV2",
    "StateSample",
    "command_version",
    "decode_pose",
    "decode_wrench",
    "deserialize_command",
    "deserialize_command_v2",
    "serialize_command",
    "serialize_command_v2",
    "serialize_teach_event",
]
