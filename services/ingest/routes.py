"""From a sample's key expression to where its bytes go: robot, channel, validity check.

A :class:`Router` parses each new key once (:mod:`services.ingest.keys`) and caches the
answer, so the hot path costs one dict lookup: a :class:`Route` (robot, channel and the
type's CDR check) or a :class:`Rejection` (the problem kind and why). A key is rejected if
it does not parse, names a type the typestore does not know (no schema could be written),
or names another type than the one configured for its topic.
"""

from __future__ import annotations

import functools
import logging
import threading
from dataclasses import dataclass, field

from rosbags.typesys import TypesysError

from cprim.pipeline.logs import ros2
from cprim.services.ingest.cdr_check import CdrCheck, compile_plan
from cprim.services.ingest.errors import BadKeyError, UnsupportedTypeError
from cprim.services.ingest.keys import KeyParser, TopicKey
from cprim.services.ingest.logfile import LogFile

_MAX_CACHED_KEYS = 10_000

logger = logging.getLogger("cprim.ingest")


@dataclass(eq=False)
class RobotState:
    """One robot (namespace): its open file and its place in the session."""

    robot: str
    file: LogFile | None = None
    part: int = 0
    channels: list[ChannelState] = field(default_factory=list)

    @property
    def total(self) -> int:
        """Messages recorded for this robot in this session."""
        return sum(channel.count for channel in self.channels)


@dataclass(eq=False)
class ChannelState:
    """One (robot, topic, type): counters that outlive a file rotation.

    ``file``/``channel_id`` say in which open file the channel is registered, under what id.
    """

    topic: str
    msgtype: str
    type_hash: str
    key: str
    is_teach: bool
    file: LogFile | None = None
    channel_id: int = 0
    count: int = 0
    last_publish_ns: int = -1
    window_start_ns: int = 0
    window_count: int = 0


@dataclass(eq=False)
class Route:
    """Where the samples of one key expression go."""

    robot: RobotState
    channel: ChannelState
    check: CdrCheck


@dataclass(frozen=True)
class Rejection:
    """Why the samples of one key expression are not recorded."""

    kind: str
    reason: str


@functools.cache
def _check_for(msgtype: str) -> CdrCheck:
    """The CDR check of a type.

    Raises ``KeyError`` or rosbags' ``TypesysError`` if the typestore does not know it.
    """
    ros2.msgdef(msgtype)  # the schema must exist, or nothing can be written
    try:
        plan = compile_plan(ros2.typestore(), msgtype)
    except UnsupportedTypeError as exc:  # once per type (cached): checked by its header only
        logger.info(
            "ingest: %s has a field of type %s: its payloads are checked by the CDR header only",
            msgtype,
            exc,
        )
        return CdrCheck(None)
    return CdrCheck(plan)


def known_type(msgtype: str) -> bool:
    """Whether the typestore knows ``msgtype`` (a schema can be written for it)."""
    try:
        _check_for(msgtype)
    except (KeyError, TypesysError):
        return False
    return True


class Router:
    """Resolve key expressions to routes, creating robots and channels as they appear.

    Parameters
    ----------
    parser
        The key parser (with the topic -> type map).
    """

    def __init__(self, parser: KeyParser) -> None:
        self._parser = parser
        self.cache: dict[str, Route | Rejection] = {}
        self.robots: dict[str, RobotState] = {}
        self._channels: dict[tuple[str, str, str], ChannelState] = {}
        self._lock = threading.Lock()

    def get(self, key: str) -> Route | Rejection:
        """The cached route of ``key`` (see :meth:`resolve`)."""
        route = self.cache.get(key)
        if route is None:
            route = self.resolve(key)
        return route

    def resolve(self, key: str) -> Route | Rejection:
        """Parse ``key`` and cache the result (the cache is bounded; it is reset when full)."""
        with self._lock:
            try:
                parsed = self._parser.parse(key)
                route: Route | Rejection = self._route(key, parsed)
            except BadKeyError as exc:
                route = Rejection(exc.kind, str(exc))
            if len(self.cache) >= _MAX_CACHED_KEYS:
                self.cache.clear()
            self.cache[key] = route
            return route

    def _route(self, key: str, parsed: TopicKey) -> Route | Rejection:
        expected = self._parser.expected_type(parsed.topic)
        if expected is not None and parsed.msgtype != expected:
            return Rejection(
                "unexpected_type",
                f"topic {parsed.topic!r} carries {expected}, the key names {parsed.msgtype}",
            )
        try:
            check = _check_for(parsed.msgtype)
        except (KeyError, TypesysError):
            return Rejection("unknown_type", f"no message definition for {parsed.msgtype}")
        robot = self.robots.get(parsed.robot)
        if robot is None:
            robot = self.robots[parsed.robot] = RobotState(parsed.robot)
        ident = (parsed.robot, parsed.mcap_topic, parsed.msgtype)
        channel = self._channels.get(ident)
        if channel is None:
            channel = ChannelState(
                topic=parsed.mcap_topic,
                msgtype=parsed.msgtype,
                type_hash=parsed.type_hash,
                key=key,
                is_teach=parsed.msgtype == ros2.TEACH_EVENT,
            )
            self._channels[ident] = channel
            robot.channels.append(channel)
        return Route(robot, channel, check)
