"""Zenoh key expressions of ROS 2 topics: which robot, which topic, which message type.

Two layouts are accepted (docs/contracts.md#key-expressions):

- **rmw_zenoh**: ``<domain>/<namespace>/<topic>/<dds type name>/<type hash>``, e.g.
  ``0/robot_7/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/RIHS01_<hex>``. The
  ROS type comes from the DDS type name (``geometry_msgs/msg/WrenchStamped``).
- **zenoh-bridge-ros2dds**: ``<namespace>/<topic>``, e.g. ``robot_7/ft_sensor/wrench``; the
  key has no type, so the topic must be in the configured topic -> type map.

Namespace and topic share the key's chunks, so they are told apart by the known topic
names (the topic -> type map, longest suffix first); a topic not in the map takes the first
``namespace_depth`` chunks as the namespace. The robot's identity is its namespace
(``robot_7``, or ``fleet/robot_7`` for a nested one). Namespace chunks must be ROS name
tokens (letters, digits, underscores, not starting with a digit): they become directory
and file names.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from cprim.schemas.robot import robot_name_problem
from cprim.services.ingest.errors import BadKeyError

Layout = Literal["rmw_zenoh", "bridge"]

#: The topics every ingest knows, and their ROS types (docs/contracts.md#topics-and-messages).
DEFAULT_TOPIC_TYPES: dict[str, str] = {
    "ft_sensor/wrench": "geometry_msgs/msg/WrenchStamped",
    "tcp_pose": "geometry_msgs/msg/PoseStamped",
    "teach/events": "cprim_msgs/msg/TeachEvent",
}
#: Default subscriptions: the rmw_zenoh layout with any domain, namespace and type hash
#: (``/**`` also matches nothing, so the bridge layout of the same topics matches too).
DEFAULT_KEYS: tuple[str, ...] = (
    "*/**/ft_sensor/wrench/**",
    "*/**/tcp_pose/**",
    "*/**/teach/events/**",
)

_NAME_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_TOPIC_TOKEN = re.compile(r"[A-Za-z0-9_]+\Z")
_ROS_TYPE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*/msg/[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class TopicKey:
    """What one Zenoh key expression says about the samples published on it.

    Attributes
    ----------
    robot
        The namespace without a leading slash: ``robot_7`` (``fleet/robot_7`` if nested).
    topic
        The topic relative to the namespace: ``ft_sensor/wrench``.
    msgtype
        The ROS 2 type name, ``geometry_msgs/msg/WrenchStamped``.
    type_hash
        The key's type hash chunk (``RIHS01_...``), or ``""`` if the key has none.
    domain
        The ROS domain id (rmw_zenoh layout), or ``None``.
    layout
        ``"rmw_zenoh"`` or ``"bridge"``.
    """

    robot: str
    topic: str
    msgtype: str
    type_hash: str
    domain: int | None
    layout: Layout

    @property
    def mcap_topic(self) -> str:
        """The topic name used in the MCAP file: ``/<namespace>/<topic>``."""
        return f"/{self.robot}/{self.topic}"


def ros_type_from_dds(dds_name: str) -> str:
    """Return the ROS 2 type of a DDS type name.

    ``geometry_msgs::msg::dds_::WrenchStamped_`` -> ``geometry_msgs/msg/WrenchStamped``;
    the form without ``dds_`` (``geometry_msgs::msg::WrenchStamped``) is accepted too.

    Raises
    ------
    BadKeyError
        ``kind="bad_type_name"`` if the name is not of either form.
    """
    parts = dds_name.split("::")
    if len(parts) == 4 and parts[2] == "dds_" and parts[3].endswith("_"):
        package, interface, name = parts[0], parts[1], parts[3][:-1]
    elif len(parts) == 3:
        package, interface, name = parts
    else:
        raise BadKeyError("bad_type_name", f"not a DDS type name: {dds_name!r}")
    ros_type = f"{package}/{interface}/{name}"
    if interface != "msg" or not _ROS_TYPE.match(ros_type):
        raise BadKeyError("bad_type_name", f"not a ROS 2 message type: {dds_name!r}")
    return ros_type


def dds_type_name(ros_type: str) -> str:
    """Return the DDS type name of a ROS 2 type (the inverse of :func:`ros_type_from_dds`)."""
    package, interface, name = ros_type.split("/")
    return f"{package}::{interface}::dds_::{name}_"


def rmw_zenoh_key(
    domain: int, robot: str, topic: str, ros_type: str, type_hash: str = "TypeHashNotSupported"
) -> str:
    """Return the rmw_zenoh key expression of a topic (what a ROS 2 publisher uses)."""
    return f"{domain}/{robot}/{topic}/{dds_type_name(ros_type)}/{type_hash}"


class KeyParser:
    """Parse key expressions into :class:`TopicKey` with a topic -> type map.

    Parameters
    ----------
    topic_types
        Known topics (relative to the namespace) and their ROS types. They decide where the
        namespace ends, and give the type of bridge-layout keys.
    namespace_depth
        Chunks of namespace in front of a topic that is not in ``topic_types``.
    """

    def __init__(self, topic_types: Mapping[str, str], namespace_depth: int = 1) -> None:
        self._topic_types = dict(topic_types)
        # Longest topics first, as chunk tuples, so ``a/b`` wins over ``b``.
        self._known = sorted(
            (tuple(topic.strip("/").split("/")) for topic in self._topic_types),
            key=len,
            reverse=True,
        )
        self._namespace_depth = namespace_depth

    def expected_type(self, topic: str) -> str | None:
        """The configured type of ``topic``, or ``None`` if the topic is not configured."""
        return self._topic_types.get(topic)

    def parse(self, key: str) -> TopicKey:
        """Parse one key expression (as received on a sample: no wildcards).

        Raises
        ------
        BadKeyError
            With ``kind`` ``bad_key`` (layout not recognised), ``bad_type_name``,
            ``bad_namespace`` (empty or not ROS name tokens) or ``untyped_topic`` (bridge
            layout on a topic that is not in the map).
        """
        chunks = key.strip("/").split("/")
        typed = [index for index, chunk in enumerate(chunks) if "::" in chunk]
        if typed:
            return self._parse_rmw(key, chunks, typed[0])
        return self._parse_bridge(key, chunks)

    def _parse_rmw(self, key: str, chunks: list[str], type_index: int) -> TopicKey:
        tail = chunks[type_index + 1 :]
        if len(tail) > 1 or type_index < 3:
            raise BadKeyError("bad_key", f"not an rmw_zenoh topic key: {key!r}")
        if not chunks[0].isdigit():
            raise BadKeyError("bad_key", f"rmw_zenoh key without a domain id: {key!r}")
        msgtype = ros_type_from_dds(chunks[type_index])
        robot, topic = self._split(key, chunks[1:type_index])
        return TopicKey(
            robot=robot,
            topic=topic,
            msgtype=msgtype,
            type_hash=tail[0] if tail else "",
            domain=int(chunks[0]),
            layout="rmw_zenoh",
        )

    def _parse_bridge(self, key: str, chunks: list[str]) -> TopicKey:
        robot, topic = self._split(key, chunks)
        msgtype = self._topic_types.get(topic)
        if msgtype is None:
            raise BadKeyError(
                "untyped_topic", f"no type in key {key!r} and topic {topic!r} is not configured"
            )
        return TopicKey(
            robot=robot, topic=topic, msgtype=msgtype, type_hash="", domain=None, layout="bridge"
        )

    def _split(self, key: str, chunks: list[str]) -> tuple[str, str]:
        """Split namespace + topic chunks into (robot, topic)."""
        if not all(_TOPIC_TOKEN.match(chunk) for chunk in chunks):
            raise BadKeyError("bad_key", f"topic name chunks are not ROS names in {key!r}")
        cut = self._namespace_depth
        for known in self._known:
            if tuple(chunks[-len(known) :]) == known:
                cut = len(chunks) - len(known)
                break
        namespace, topic = chunks[: max(cut, 0)], chunks[max(cut, 0) :]
        if not namespace or not topic:
            raise BadKeyError("bad_namespace", f"no robot namespace in {key!r}")
        if not all(_NAME_TOKEN.match(chunk) for chunk in namespace):
            raise BadKeyError("bad_namespace", f"namespace is not a ROS name in {key!r}")
        robot = "/".join(namespace)
        problem = robot_name_problem(robot)
        if problem is not None:  # the one rule of schemas.robot (its length, here)
            raise BadKeyError("bad_namespace", f"{problem} in {key[:100]!r}")
        return robot, "/".join(topic)
