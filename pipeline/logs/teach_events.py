"""Teach events (``cprim_msgs/msg/TeachEvent``) and the whole-recording type.

A :class:`Recording` is everything a log holds for segmentation: its streams as one
``Demonstration`` covering the whole log, and the teacher's start / stop / discard marks.
Events are read from MCAP files here (front to back, so that a file cut short still gives
its complete chunks) and from rosbag2 folders in :mod:`pipeline.logs.rosbag2`.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.records import Channel, Message, Schema

from cprim.pipeline.errors import CorruptLogError, LogReadError, MissingChannelError
from cprim.pipeline.logs import ros2
from cprim.pipeline.logs.mcap_stream import DecodeLimits, iter_records
from cprim.schemas.demonstration import Demonstration
from cprim.schemas.segmentation import TeachEvent, TeachEventKind

_NS_PER_S = 1_000_000_000
_OUT_OF_DATA = (EndOfFile, struct.error, RecordLengthLimitExceeded)
_KINDS = {kind.value: kind for kind in TeachEventKind}


@dataclass(frozen=True)
class Recording:
    """A whole log, for cutting into demonstrations.

    Attributes
    ----------
    demonstration
        Both streams over the whole log, in the base frame (compensated if a tool was
        given); ``source`` is the path.
    events
        The teach events in time order (empty if the log has none).
    warnings
        One-line messages about what was recovered or assumed.
    wrench_frame_id
        The frame the log's wrench headers name, where it is not ``demonstration.frame_id``
        (a raw sensor frame such as ``link_ft``, no tool given): kept by ``cprim import`` in
        the file it writes, so that the fact it was never rotated is not lost. ``None``: the
        wrench is in the demonstration's frame (or was compensated into it).
    """

    demonstration: Demonstration
    events: tuple[TeachEvent, ...] = ()
    warnings: tuple[str, ...] = ()
    wrench_frame_id: str | None = None


def decode_teach_events(
    payloads: Sequence[bytes],
    log_time_ns: Sequence[int],
    where: str,
    deserialize: Callable[[bytes, str], Any] | None = None,
) -> tuple[TeachEvent, ...]:
    """Decode ``TeachEvent`` payloads; sorted by time (stable).

    Parameters
    ----------
    payloads
        Length K: CDR payloads with their encapsulation header (or, with ``deserialize``,
        what it decodes: a ROS 1 bag's bytes).
    log_time_ns
        Length K: the log's receive times, used where a header stamp is zero.
    where
        ``<file>: topic <topic>``, the prefix of messages.
    deserialize
        ``(bytes, msgtype) -> message``; default the project's CDR typestore.

    Raises
    ------
    CorruptLogError
        If a payload does not decode or its ``event`` is not start, stop or discard; names
        the message index.
    """
    decode = deserialize or ros2.typestore().deserialize_cdr
    events: list[TeachEvent] = []
    for index, (payload, log_time) in enumerate(zip(payloads, log_time_ns, strict=True)):
        try:
            message: Any = decode(payload, ros2.TEACH_EVENT)
            stamp = message.header.stamp
            t_ns = int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)
            name = str(message.event).strip().lower()
            label = str(message.label)
        except Exception as exc:
            raise CorruptLogError(
                f"{where}: message {index}: not a valid {ros2.TEACH_EVENT} ({exc})"
            ) from exc
        if name not in _KINDS:
            raise CorruptLogError(
                f"{where}: message {index}: unknown teach event {message.event!r} "
                f"(expected {', '.join(_KINDS)})"
            )
        events.append(TeachEvent(t_ns=t_ns or int(log_time), event=_KINDS[name], label=label))
    return tuple(sorted(events, key=lambda event: event.t_ns))


def pick_events_topic(where: str, topics: Sequence[str], topic: str | None) -> str | None:
    """The teach-event topic among ``topics`` (all of the TeachEvent type).

    Returns ``None`` if there is none and none was asked for.

    Raises
    ------
    MissingChannelError
        If ``topic`` is given but not among them, or there are several and none is given.
    """
    if topic is not None:
        if topic not in topics:
            raise MissingChannelError(f"{where}: no {ros2.TEACH_EVENT} channel {topic!r}")
        return topic
    if len(set(topics)) > 1:
        raise MissingChannelError(
            f"{where}: several {ros2.TEACH_EVENT} channels ({', '.join(sorted(set(topics)))}); "
            "name the one to use"
        )
    return topics[0] if topics else None


def read_teach_events_mcap(
    path: str | Path, topic: str | None = None, limits: DecodeLimits | None = None
) -> tuple[TeachEvent, ...]:
    """The teach events of a ROS 2 MCAP file (none if it has no TeachEvent channel).

    Parameters
    ----------
    path
        The ``.mcap`` file.
    topic
        The channel, if the file has several of the type.
    limits
        How much the file may decompress to (:mod:`pipeline.logs.mcap_stream`).

    Raises
    ------
    LogReadError
        If the file cannot be read; ``LogTooLargeError`` past ``limits``.
    MissingChannelError, CorruptLogError
        If the channel choice is ambiguous or missing, or a message does not decode.
    """
    source = Path(path)
    found: dict[str, tuple[list[bytes], list[int]]] = {}
    event_schemas: set[int] = set()
    event_topics: dict[int, str] = {}
    try:
        size = source.stat().st_size
        with source.open("rb") as stream:
            try:
                for record in iter_records(stream, size, str(source), limits):
                    if isinstance(record, Schema) and record.name == ros2.TEACH_EVENT:
                        event_schemas.add(record.id)
                    elif isinstance(record, Channel) and record.schema_id in event_schemas:
                        event_topics[record.id] = record.topic
                    elif isinstance(record, Message) and record.channel_id in event_topics:
                        topic = event_topics[record.channel_id]
                        payloads, times = found.setdefault(topic, ([], []))
                        payloads.append(record.data)
                        times.append(record.log_time)
            except _OUT_OF_DATA:
                pass  # cut short: keep the events of the complete chunks
    except LogReadError:
        raise
    except OSError as exc:
        raise LogReadError(f"{source}: cannot read ({exc.strerror or exc})") from exc
    except Exception as exc:
        raise CorruptLogError(f"{source}: corrupt MCAP file ({type(exc).__name__}: {exc})") from exc
    chosen = pick_events_topic(str(source), list(found), topic)
    if chosen is None:
        return ()
    payloads, times = found[chosen]
    return decode_teach_events(payloads, times, f"{source}: topic {chosen}")
