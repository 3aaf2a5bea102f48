"""Read one demonstration from a ROS 2 MCAP file (WrenchStamped + PoseStamped, CDR).

The file is read front to back with :func:`pipeline.logs.mcap_stream.iter_records` (CRCs
checked, decompression bounded by :class:`~pipeline.logs.mcap_stream.DecodeLimits`), so a
file cut short by a crash still gives every message of its complete chunks; the open chunk
is lost. Every failure leaves as a :class:`~pipeline.errors.LogReadError` subclass naming
the file; library exceptions are kept as ``__cause__``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.records import Channel, Message, Schema

from cprim.pipeline.errors import CorruptLogError, LogReadError, MissingChannelError
from cprim.pipeline.logs import ros2
from cprim.pipeline.logs._common import LoadedDemonstration, build_demonstration
from cprim.pipeline.logs.mcap_stream import DecodeLimits, iter_records

_MAGIC = b"\x89MCAP0\r\n"
#: What the stream reader raises when the data stops in the middle of a record: a short
#: read of an integer field gives ``struct.error``, a short record ``EndOfFile``, and a
#: record longer than the rest of the file ``RecordLengthLimitExceeded``.
_OUT_OF_DATA = (EndOfFile, struct.error, RecordLengthLimitExceeded)


@dataclass
class _Channel:
    """One channel seen in the file, with the raw messages kept if its type is wanted."""

    topic: str
    msgtype: str
    message_encoding: str
    log_time_ns: list[int] = field(default_factory=list)
    payloads: list[bytes] = field(default_factory=list)

    @property
    def label(self) -> str:
        encoding = (
            "" if self.message_encoding == ros2.MESSAGE_ENCODING else f", {self.message_encoding}"
        )
        return f"{self.topic}: {self.msgtype or '(no schema)'}{encoding}"

    def has_type(self, msgtype: str) -> bool:
        return self.msgtype == msgtype and self.message_encoding == ros2.MESSAGE_ENCODING


def _scan(
    path: Path, limits: DecodeLimits | None, *, tf: bool = False
) -> tuple[dict[int, _Channel], bool]:
    """Collect the messages of every wrench and pose channel; say whether the file was cut."""
    wanted: tuple[str, ...] = (ros2.WRENCH_STAMPED, ros2.POSE_STAMPED)
    if tf:
        wanted = (*wanted, *ros2.TF_TYPES)
    channels: dict[int, _Channel] = {}
    schemas: dict[int, str] = {}
    try:
        size = path.stat().st_size
        with path.open("rb") as stream:
            head = stream.read(len(_MAGIC))
            if head != _MAGIC:
                shown = "empty file" if not head else f"starts with {head!r}"
                raise CorruptLogError(f"{path}: not an MCAP file ({shown})")
            stream.seek(max(0, size - len(_MAGIC)))
            ends_with_magic = size >= 2 * len(_MAGIC) and stream.read() == _MAGIC
            stream.seek(0)
            try:
                for record in iter_records(stream, size, str(path), limits):
                    if isinstance(record, Schema):
                        schemas[record.id] = record.name
                    elif isinstance(record, Channel) and record.id not in channels:
                        name = schemas.get(record.schema_id, "")
                        channels[record.id] = _Channel(record.topic, name, record.message_encoding)
                    elif isinstance(record, Message):
                        seen = channels.get(record.channel_id)
                        if seen is not None and seen.msgtype in wanted:
                            seen.log_time_ns.append(record.log_time)
                            seen.payloads.append(record.data)
            except _OUT_OF_DATA as exc:
                if ends_with_magic:
                    raise CorruptLogError(
                        f"{path}: corrupt MCAP record ({type(exc).__name__}: {exc})"
                    ) from exc
                return channels, True
    except LogReadError:
        raise
    except OSError as exc:
        raise LogReadError(f"{path}: cannot read ({exc.strerror or exc})") from exc
    except Exception as exc:
        raise CorruptLogError(f"{path}: corrupt MCAP file ({type(exc).__name__}: {exc})") from exc
    return channels, False


def _listing(channels: dict[int, _Channel]) -> str:
    if not channels:
        return "the file has no messages"
    return "the file has " + ", ".join(sorted({c.label for c in channels.values()}))


def _select(
    path: Path, channels: dict[int, _Channel], msgtype: str, topic: str | None, flag: str
) -> _Channel:
    """Pick the channel of ``msgtype``, by ``topic`` if given, else the only one."""
    if topic is not None:
        named = [c for c in channels.values() if c.topic == topic]
        if not named:
            raise MissingChannelError(
                f"{path}: {flag} {topic}: no channel of that name; {_listing(channels)}"
            )
        typed = [c for c in named if c.has_type(msgtype)]
        if not typed:
            raise MissingChannelError(
                f"{path}: channel {topic!r} is not {msgtype} with cdr encoding; "
                f"{_listing(channels)}"
            )
        if len(typed) > 1:
            raise MissingChannelError(f"{path}: {len(typed)} channels named {topic!r}")
        return typed[0]
    typed = [c for c in channels.values() if c.has_type(msgtype)]
    if not typed:
        hint = ""
        tf = any(c.msgtype in ros2.TF_TYPES for c in channels.values())
        if msgtype == ros2.POSE_STAMPED and tf:
            hint = " (it has TF: --pose-from-tf BASE:TOOL takes the pose from it)"
        raise MissingChannelError(f"{path}: no {msgtype} channel; {_listing(channels)}{hint}")
    if len(typed) > 1:
        topics = ", ".join(c.topic for c in typed)
        raise MissingChannelError(
            f"{path}: several {msgtype} channels ({topics}); pass {flag} to choose one; "
            f"{_listing(channels)}"
        )
    return typed[0]


def _decode(path: Path, channel: _Channel, warnings: list[str]) -> ros2.StampedBatch:
    """Decode a channel; fall back to log times if every header stamp is zero."""
    where = f"{path}: topic {channel.topic}"
    return ros2.decode_topic(
        where,
        channel.payloads,
        channel.msgtype,
        channel.log_time_ns,
        warnings=warnings,
        clock="MCAP log times",
    )


def _frame_id(
    path: Path,
    *,
    pose: _Channel,
    poses: ros2.StampedBatch,
    wrench: _Channel,
    wrenches: ros2.StampedBatch,
    warnings: list[str],
) -> str:
    """Return the pose header frame (``"base"`` if empty); warn if frames disagree."""
    pose_frames = sorted(set(poses.frame_ids))
    wrench_frames = sorted(set(wrenches.frame_ids))
    pose_frame = poses.frame_ids[0] if poses.frame_ids else ""
    if len(pose_frames) > 1:
        warnings.append(
            f"{path}: topic {pose.topic}: header frames vary "
            f"({', '.join(map(repr, pose_frames))}); using the first, {pose_frame!r}"
        )
    if any(frame != pose_frame for frame in wrench_frames):
        warnings.append(
            f"{path}: topic {wrench.topic}: wrench frame "
            f"{', '.join(map(repr, wrench_frames))} differs from pose frame {pose_frame!r}; "
            "forces are taken as given in the pose frame"
        )
    return pose_frame or "base"


def _tf_pose(
    path: Path, channels: dict[int, _Channel], frames: tuple[str, str]
) -> ros2.StampedBatch:
    tf_channels = [c for c in channels.values() if c.msgtype in ros2.TF_TYPES and c.payloads]
    if not tf_channels:
        raise MissingChannelError(
            f"{path}: --pose-from-tf {frames[0]}:{frames[1]}: no TF channel; {_listing(channels)}"
        )
    messages = []
    for channel in tf_channels:
        static = channel.topic.rstrip("/").endswith("tf_static")
        try:
            decoded = ros2.deserialize_all(channel.payloads, channel.msgtype)
        except CorruptLogError as exc:
            raise CorruptLogError(f"{path}: topic {channel.topic}: {exc}") from exc.__cause__
        messages += [(message, static) for message in decoded]
    from cprim.pipeline.logs.tf import pose_from_tf  # noqa: PLC0415 - scipy only when asked

    return pose_from_tf(str(path), messages, *frames)


def read_demonstration_mcap(
    path: str | Path,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    pose_from_tf: tuple[str, str] | None = None,
    limits: DecodeLimits | None = None,
) -> LoadedDemonstration:
    """Read the demonstration held in one ROS 2 MCAP file.

    Parameters
    ----------
    path
        The ``.mcap`` file.
    wrench_topic, pose_topic
        Topic of the ``WrenchStamped`` / ``PoseStamped`` channel; needed only when the file
        has several channels of that type.
    pose_from_tf
        ``(BASE, TOOL)``: the pose of TOOL in BASE from the file's ``tf2_msgs/msg/TFMessage``
        channels instead of a ``PoseStamped`` channel (:mod:`pipeline.logs.tf`).
    limits
        How much the file may decompress to (default
        :class:`~pipeline.logs.mcap_stream.DecodeLimits`: 64 MiB a chunk, 1 GiB a file).

    Returns
    -------
    LoadedDemonstration
        Sample times are the header stamps (``sec * 1e9 + nanosec``, ns) in file order;
        positions in m, orientations (x, y, z, w), forces in N, torques in N m; the frame is
        the pose header frame (``"base"`` if empty).

    Raises
    ------
    LogReadError
        If the file cannot be opened.
    LogTooLargeError
        If a chunk or the file decompresses to more than ``limits`` allow.
    MissingChannelError
        If a channel is missing, ambiguous, or a given topic is absent or of the wrong type.
    CorruptLogError
        If the file is not MCAP, fails a CRC, holds a bad record or an undecodable message.
    InvalidDemonstrationError
        If the streams do not make a valid demonstration (too short, not finite, time not
        increasing); the message names the file, topic, field and sample.
    """
    source = Path(path)
    channels, truncated = _scan(source, limits, tf=pose_from_tf is not None)
    try:
        wrench = _select(source, channels, ros2.WRENCH_STAMPED, wrench_topic, "--wrench-topic")
        pose = None
        if pose_from_tf is None:
            pose = _select(source, channels, ros2.POSE_STAMPED, pose_topic, "--pose-topic")
    except MissingChannelError as exc:
        if not truncated:
            raise
        raise MissingChannelError(
            f"{exc} (the file is truncated: what followed the last complete chunk is lost)"
        ) from exc
    warnings: list[str] = []
    if truncated:
        warnings.append(
            f"{source}: file is truncated (no footer); recovered {len(wrench.payloads)} wrench "
            f"and {len(pose.payloads) if pose else 'TF'} pose messages"
        )
    wrenches = _decode(source, wrench, warnings)
    if pose is None:
        assert pose_from_tf is not None
        poses = _tf_pose(source, channels, pose_from_tf)
        pose = _Channel(f"TF {pose_from_tf[0]} -> {pose_from_tf[1]}", ros2.POSE_STAMPED, "cdr")
    else:
        poses = _decode(source, pose, warnings)
    frame_id = _frame_id(
        source, pose=pose, poses=poses, wrench=wrench, wrenches=wrenches, warnings=warnings
    )
    wrench_frame = next((f for f in wrenches.frame_ids if f), frame_id)
    fields: dict[str, Any] = {
        "frame_id": frame_id,
        "pose_t_ns": poses.stamp_ns,
        "position_m": poses.values[:, 0:3],
        "orientation_xyzw": poses.values[:, 3:7],
        "wrench_t_ns": wrenches.stamp_ns,
        "force_n": wrenches.values[:, 0:3],
        "torque_nm": wrenches.values[:, 3:6],
    }
    pose_label = pose.topic if pose_from_tf is not None else f"topic {pose.topic}"
    labels = {"pose": pose_label, "wrench": f"topic {wrench.topic}"}
    demo = build_demonstration(str(source), fields, stream_labels=labels)
    kept = wrench_frame if wrench_frame != frame_id else None
    return LoadedDemonstration(demonstration=demo, warnings=tuple(warnings), wrench_frame_id=kept)
