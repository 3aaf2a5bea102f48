"""Read a rosbag2 folder (``metadata.yaml`` + ``.mcap`` or ``.db3``) with rosbags' AnyReader.

Channels: ``geometry_msgs/msg/WrenchStamped`` and ``geometry_msgs/msg/PoseStamped`` make
the demonstration (picked by type, or by topic when there are several), and an optional
``cprim_msgs/msg/TeachEvent`` channel gives the teach events. Times are the header stamps
(the bag's receive times if every stamp is zero). The payloads are decoded with the
project's typestore (:mod:`pipeline.logs.ros2`), whatever definitions the bag embeds.

Without a tool the wrench is taken as the compensated contact force in the pose's frame; with
a :class:`~schemas.tool.ToolModel` the pose is the tracked frame in the world and the wrench
the raw sensor reading, and both are compensated (:func:`pipeline.compensation.apply_tool`).

Before rosbags opens the folder, :func:`pipeline.logs.bag_limits.check_bag` checks it against
the decode limits (:class:`~pipeline.logs.mcap_stream.DecodeLimits`, the same as for MCAP
files: per message or chunk, and per bag).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

from cprim.pipeline.compensation import compensate_demonstration
from cprim.pipeline.errors import CorruptLogError, LogReadError, MissingChannelError
from cprim.pipeline.logs import ros2
from cprim.pipeline.logs._common import LoadedDemonstration, build_demonstration
from cprim.pipeline.logs.bag_limits import check_bag
from cprim.pipeline.logs.mcap_stream import DecodeLimits
from cprim.pipeline.logs.teach_events import Recording, decode_teach_events, pick_events_topic
from cprim.schemas.segmentation import TeachEvent
from cprim.schemas.tool import ToolModel


@dataclass
class _Topic:
    """The messages of one connection."""

    topic: str
    msgtype: str
    log_time_ns: list[int] = field(default_factory=list)
    payloads: list[bytes] = field(default_factory=list)


_WANTED = (ros2.WRENCH_STAMPED, ros2.POSE_STAMPED, ros2.TEACH_EVENT)


def _scan(path: Path, limits: DecodeLimits | None) -> list[_Topic]:
    """Collect the raw messages of every wrench, pose and teach-event connection."""
    if not (path / "metadata.yaml").is_file():
        raise LogReadError(f"{path}: not a rosbag2 folder (no metadata.yaml)")
    check_bag(path, limits)
    try:
        with AnyReader([path], default_typestore=ros2.typestore()) as reader:
            wanted = [c for c in reader.connections if c.msgtype in _WANTED]
            topics = {c.id: _Topic(c.topic, c.msgtype) for c in wanted}
            if wanted:
                for connection, log_time, raw in reader.messages(connections=wanted):
                    topics[connection.id].log_time_ns.append(int(log_time))
                    topics[connection.id].payloads.append(bytes(raw))
            listing = [f"{c.topic}: {c.msgtype}" for c in reader.connections]
    except OSError as exc:
        raise LogReadError(f"{path}: cannot read ({exc.strerror or exc})") from exc
    except Exception as exc:
        raise CorruptLogError(
            f"{path}: not a readable rosbag2 folder ({type(exc).__name__}: {exc})"
        ) from exc
    if not any(t.msgtype != ros2.TEACH_EVENT for t in topics.values()):
        shown = ", ".join(listing) if listing else "no connections"
        raise MissingChannelError(f"{path}: no wrench or pose connection; the bag has {shown}")
    return list(topics.values())


def _select(path: Path, topics: Sequence[_Topic], msgtype: str, name: str | None) -> _Topic:
    typed = [t for t in topics if t.msgtype == msgtype]
    if name is not None:
        named = [t for t in typed if t.topic == name]
        if not named:
            have = ", ".join(f"{t.topic}: {t.msgtype}" for t in topics)
            raise MissingChannelError(f"{path}: no {msgtype} topic {name!r}; the bag has {have}")
        return named[0]
    if not typed:
        have = ", ".join(f"{t.topic}: {t.msgtype}" for t in topics)
        raise MissingChannelError(f"{path}: no {msgtype} topic; the bag has {have}")
    if len(typed) > 1:
        raise MissingChannelError(
            f"{path}: several {msgtype} topics ({', '.join(t.topic for t in typed)}); "
            "name the one to use"
        )
    return typed[0]


def _decode(path: Path, topic: _Topic, warnings: list[str]) -> ros2.StampedBatch:
    where = f"{path}: topic {topic.topic}"
    return ros2.decode_topic(
        where,
        topic.payloads,
        topic.msgtype,
        topic.log_time_ns,
        warnings=warnings,
        clock="bag times",
    )


def read_recording_rosbag2(
    path: str | Path,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    events_topic: str | None = None,
    tool: ToolModel | None = None,
    with_events: bool = True,
    limits: DecodeLimits | None = None,
) -> Recording:
    """Read a rosbag2 folder as a whole recording: both streams and the teach events.

    Parameters
    ----------
    path
        The bag folder (with ``metadata.yaml``).
    wrench_topic, pose_topic, events_topic
        The topic to use where the bag has several of that type.
    tool
        If given, the streams are raw (tracked pose in the world, sensor-frame wrench) and
        are compensated with it.
    with_events
        Read the teach events (``False``: leave them out, and do not fail on them).
    limits
        How much the bag may decompress to (default
        :class:`~pipeline.logs.mcap_stream.DecodeLimits`: 64 MiB a message or chunk, 1 GiB
        the bag).

    Raises
    ------
    LogReadError
        If the folder cannot be read or has no ``metadata.yaml``.
    LogTooLargeError
        If a message, a chunk or the bag decompresses to more than ``limits`` allow; raised
        before rosbags reads the bag.
    MissingChannelError
        If a stream is missing or ambiguous.
    CorruptLogError
        If the bag or a message cannot be decoded.
    InvalidDemonstrationError
        If the streams do not make a demonstration (names the topic, field and sample).
    """
    source = Path(path)
    topics = _scan(source, limits)
    wrench = _select(source, topics, ros2.WRENCH_STAMPED, wrench_topic)
    pose = _select(source, topics, ros2.POSE_STAMPED, pose_topic)
    warnings: list[str] = []
    wrenches = _decode(source, wrench, warnings)
    poses = _decode(source, pose, warnings)
    frame = poses.frame_ids[0] if poses.frame_ids else ""
    if tool is None and any(f != frame for f in set(wrenches.frame_ids)):
        warnings.append(
            f"{source}: topic {wrench.topic}: wrench frame differs from pose frame {frame!r}; "
            "forces are taken as given in the pose frame"
        )
    fields: dict[str, Any] = {
        "frame_id": frame or "base",
        "pose_t_ns": poses.stamp_ns,
        "position_m": poses.values[:, 0:3],
        "orientation_xyzw": poses.values[:, 3:7],
        "wrench_t_ns": wrenches.stamp_ns,
        "force_n": wrenches.values[:, 0:3],
        "torque_nm": wrenches.values[:, 3:6],
    }
    labels = {"pose": f"topic {pose.topic}", "wrench": f"topic {wrench.topic}"}
    demo = build_demonstration(str(source), fields, stream_labels=labels)
    if tool is not None:
        demo = compensate_demonstration(demo, tool)
    event_topics = [t for t in topics if t.msgtype == ros2.TEACH_EVENT]
    chosen = None
    if with_events:
        chosen = pick_events_topic(str(source), [t.topic for t in event_topics], events_topic)
    events: tuple[TeachEvent, ...] = ()
    if chosen is not None:
        topic = next(t for t in event_topics if t.topic == chosen)
        events = decode_teach_events(
            topic.payloads, topic.log_time_ns, f"{source}: topic {topic.topic}"
        )
    return Recording(demonstration=demo, events=events, warnings=tuple(warnings))


def read_demonstration_rosbag2(
    path: str | Path,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    tool: ToolModel | None = None,
    limits: DecodeLimits | None = None,
) -> LoadedDemonstration:
    """Read a rosbag2 folder as one demonstration (see :func:`read_recording_rosbag2`)."""
    recording = read_recording_rosbag2(
        path,
        wrench_topic=wrench_topic,
        pose_topic=pose_topic,
        tool=tool,
        with_events=False,
        limits=limits,
    )
    return LoadedDemonstration(demonstration=recording.demonstration, warnings=recording.warnings)
