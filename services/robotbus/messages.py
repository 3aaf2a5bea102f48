"""CDR messages of the robot bus: state, teach events and the executor's commands.

State is the two streams a robot publishes anyway (``WrenchStamped`` of the F/T sensor,
``PoseStamped`` of the tool), serialised as in the logs (:mod:`pipeline.logs.ros2`). The
executor's command is ``cprim_msgs/msg/ImpedanceCommand`` (``schemas/msg``): a mode, the
set-point ``x*`` and the full 3x3 stiffness ``K`` and damping ``D``, row-major, base frame.
Every decoder raises :class:`~services.robotbus.errors.BadMessageError` with one line.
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
    "CommandMode",
    "ImpedanceCommand",
    "StateSample",
    "decode_pose",
    "decode_wrench",
    "deserialize_command",
    "serialize_command",
    "serialize_teach_event",
]
