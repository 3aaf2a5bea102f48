"""Read a bag with rosbags' AnyReader: a rosbag2 folder, or a ROS 1 ``.bag`` file.

Channels: ``geometry_msgs/msg/WrenchStamped`` and ``geometry_msgs/msg/PoseStamped`` make
the demonstration (picked by type, or by topic when there are several), and an optional
``cprim_msgs/msg/TeachEvent`` channel gives the teach events. Where a bag has no
``PoseStamped``, the pose can come from its TF tree (``tf2_msgs/msg/TFMessage`` on ``/tf``
and ``/tf_static``) for a named frame pair (:mod:`pipeline.logs.tf`). Times are the header
stamps (the bag's receive times if every stamp is zero). rosbag2 payloads are decoded with
the project's typestore (:mod:`pipeline.logs.ros2`), whatever definitions the bag embeds;
ROS 1 payloads with the definitions the bag carries (every ROS 1 bag does).

Without a tool the wrench is taken as the compensated contact force, used in the pose's
frame; its own header frame is kept in :attr:`Recording.wrench_frame_id`. With a
:class:`~schemas.tool.ToolModel` the pose is the tracked frame in the world and the wrench
the raw sensor reading, and both are compensated (:func:`pipeline.compensation.apply_tool`).

Before rosbags opens the bag, :mod:`pipeline.logs.bag_limits` checks it against the decode
limits (:class:`~pipeline.logs.mcap_stream.DecodeLimits`: per message or chunk, per bag).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

from cprim.pipeline.compensation import compensate_demonstration
from cprim.pipeline.errors import CorruptLogError, LogReadError, MissingChannelError
from cprim.pipeline.logs import ros2
from cprim.pipeline.logs._common import build_demonstration
from cprim.pipeline.logs.bag_limits import check_bag, check_rosbag1
from cprim.pipeline.logs.mcap_stream import DecodeLimits
from cprim.pipeline.logs.teach_events import Recording, decode_teach_events, pick_events_topic
from cprim.pipeline.logs.tf import pose_from_tf
from cprim.schemas.segmentation import TeachEvent
from cprim.schemas.tool import ToolModel

Deserialize = Callable[[bytes, str], Any]


@dataclass
class _Topic:
    """The raw messages of one connection."""

    topic: str
    msgtype: str
    log_time_ns: list[int] = field(default_factory=list)
    payloads: list[bytes] = field(default_factory=list)


@dataclass
class _Bag:
    """What was read: the wanted topics, every connection's ``topic: type``, the decoder."""

    topics: list[_Topic]
    listing: list[str]
    deserialize: Deserialize


_WANTED = (ros2.WRENCH_STAMPED, ros2.POSE_STAMPED, ros2.TEACH_EVENT, *ros2.TF_TYPES)


def _scan(path: Path, limits: DecodeLimits | None, *, ros1: bool) -> _Bag:
    """Check the bag against the limits, then collect the wanted connections' messages."""
    what = "ROS 1 bag" if ros1 else "rosbag2 folder"
    if ros1:
        check_rosbag1(path, limits)
    else:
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
            listing = sorted({f"{c.topic}: {c.msgtype}" for c in reader.connections})
            # ROS 1 bytes decode with the bag's own definitions (the store outlives the reader).
            deserialize = reader.typestore.deserialize_ros1 if ros1 else None
    except OSError as exc:
        raise LogReadError(f"{path}: cannot read ({exc.strerror or exc})") from exc
    except Exception as exc:
        raise CorruptLogError(
            f"{path}: not a readable {what} ({type(exc).__name__}: {exc})"
        ) from exc
    return _Bag(list(topics.values()), listing, deserialize or ros2.typestore().deserialize_cdr)


def _has(bag: _Bag) -> str:
    return "the bag has " + (", ".join(bag.listing) if bag.listing else "no connections")


def _select(path: Path, bag: _Bag, msgtype: str, name: str | None, flag: str) -> _Topic:
    typed = [t for t in bag.topics if t.msgtype == msgtype]
    if name is not None:
        named = [t for t in typed if t.topic == name]
        if not named:
            raise MissingChannelError(
                f"{path}: {flag} {name}: no {msgtype} topic of that name; {_has(bag)}"
            )
        return named[0]
    if not typed:
        hint = ""
        if msgtype == ros2.POSE_STAMPED and any(t.msgtype in ros2.TF_TYPES for t in bag.topics):
            hint = " (it has TF: --pose-from-tf BASE:TOOL takes the pose from it)"
        raise MissingChannelError(f"{path}: no {msgtype} topic; {_has(bag)}{hint}")
    if len(typed) > 1:
        raise MissingChannelError(
            f"{path}: several {msgtype} topics ({', '.join(t.topic for t in typed)}); "
            f"pass {flag} to choose one; {_has(bag)}"
        )
    return typed[0]


def _decode(path: Path, bag: _Bag, topic: _Topic, warnings: list[str]) -> ros2.StampedBatch:
    where = f"{path}: topic {topic.topic}"
    messages = []
    for index, payload in enumerate(topic.payloads):
        try:
            messages.append(bag.deserialize(payload, topic.msgtype))
        except Exception as exc:
            raise CorruptLogError(
                f"{where}: message {index}: not a valid {topic.msgtype} ({exc})"
            ) from exc
    try:
        batch = ros2.stamped_from_messages(messages, topic.msgtype)
    except CorruptLogError as exc:
        raise CorruptLogError(f"{where}: {exc}") from exc.__cause__
    return ros2.with_log_times(where, batch, topic.log_time_ns, warnings, "bag times")


def _tf_pose(path: Path, bag: _Bag, frames: tuple[str, str]) -> ros2.StampedBatch:
    tf_topics = [t for t in bag.topics if t.msgtype in ros2.TF_TYPES]
    if not tf_topics:
        raise MissingChannelError(
            f"{path}: --pose-from-tf {frames[0]}:{frames[1]}: no TF topic; {_has(bag)}"
        )
    messages = []
    for topic in tf_topics:
        static = topic.topic.rstrip("/").endswith("tf_static")
        for index, payload in enumerate(topic.payloads):
            try:
                messages.append((bag.deserialize(payload, topic.msgtype), static))
            except Exception as exc:
                raise CorruptLogError(
                    f"{path}: topic {topic.topic}: message {index}: not a valid "
                    f"{topic.msgtype} ({exc})"
                ) from exc
    return pose_from_tf(str(path), messages, *frames)


def read_bag_recording(
    path: str | Path,
    *,
    ros1: bool,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    events_topic: str | None = None,
    pose_from_tf: tuple[str, str] | None = None,
    tool: ToolModel | None = None,
    with_events: bool = True,
    limits: DecodeLimits | None = None,
) -> Recording:
    """Read a bag as a whole recording: both streams and the teach events.

    Parameters
    ----------
    path
        A rosbag2 folder (with ``metadata.yaml``), or with ``ros1`` a ROS 1 ``.bag`` file.
    ros1
        Whether ``path`` is a ROS 1 bag.
    wrench_topic, pose_topic, events_topic
        The topic to use where the bag has several of that type.
    pose_from_tf
        ``(BASE, TOOL)``: take the pose of TOOL in BASE from the TF tree instead of a
        ``PoseStamped`` topic (:func:`pipeline.logs.tf.pose_from_tf`).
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
        If the bag cannot be read (no ``metadata.yaml``, not a ROS 1 bag).
    LogTooLargeError
        If a message, a chunk or the bag decompresses to more than ``limits`` allow; raised
        before rosbags reads the bag.
    MissingChannelError
        If a stream is missing or ambiguous; the message lists every topic and its type.
    CorruptLogError
        If the bag or a message cannot be decoded.
    InvalidDemonstrationError
        If the streams do not make a demonstration (names the topic, field and sample).
    """
    source = Path(path)
    bag = _scan(source, limits, ros1=ros1)
    wrench = _select(source, bag, ros2.WRENCH_STAMPED, wrench_topic, "--wrench-topic")
    warnings: list[str] = []
    wrenches = _decode(source, bag, wrench, warnings)
    if pose_from_tf is not None:
        poses = _tf_pose(source, bag, pose_from_tf)
        pose_label = f"TF {pose_from_tf[0]} -> {pose_from_tf[1]}"
    else:
        pose = _select(source, bag, ros2.POSE_STAMPED, pose_topic, "--pose-topic")
        poses = _decode(source, bag, pose, warnings)
        pose_label = f"topic {pose.topic}"
    frame = (poses.frame_ids[0] if poses.frame_ids else "") or "base"
    wrench_frames = sorted({f or frame for f in wrenches.frame_ids})
    wrench_frame = wrench_frames[0] if wrench_frames else frame
    if tool is None and wrench_frame != frame:
        warnings.append(
            f"{source}: topic {wrench.topic}: wrench frame {wrench_frame!r} differs from pose "
            f"frame {frame!r}; forces are taken as given in the pose frame"
        )
    fields: dict[str, Any] = {
        "frame_id": frame,
        "pose_t_ns": poses.stamp_ns,
        "position_m": poses.values[:, 0:3],
        "orientation_xyzw": poses.values[:, 3:7],
        "wrench_t_ns": wrenches.stamp_ns,
        "force_n": wrenches.values[:, 0:3],
        "torque_nm": wrenches.values[:, 3:6],
    }
    labels = {"pose": pose_label, "wrench": f"topic {wrench.topic}"}
    demo = build_demonstration(str(source), fields, stream_labels=labels)
    if tool is not None:
        demo = compensate_demonstration(demo, tool)
    event_topics = [t for t in bag.topics if t.msgtype == ros2.TEACH_EVENT]
    chosen = None
    if with_events:
        chosen = pick_events_topic(str(source), [t.topic for t in event_topics], events_topic)
    events: tuple[TeachEvent, ...] = ()
    if chosen is not None:
        topic = next(t for t in event_topics if t.topic == chosen)
        events = decode_teach_events(
            topic.payloads, topic.log_time_ns, f"{source}: topic {topic.topic}", bag.deserialize
        )
    kept = wrench_frame if tool is None and wrench_frame != demo.frame_id else None
    return Recording(
        demonstration=demo, events=events, warnings=tuple(warnings), wrench_frame_id=kept
    )


__all__ = ["Deserialize", "read_bag_recording"]
