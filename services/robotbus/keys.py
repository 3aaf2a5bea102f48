"""Topics of the robot bus and their Zenoh keys (docs/contracts.md#key-expressions).

A robot publishes under the rmw_zenoh layout,
``<domain>/<robot>/<topic>/<dds type name>/<type hash>``, so a ROS 2 robot on rmw_zenoh is
a publisher without a bridge and ``cprim ingest`` records it unchanged. Subscribers use
``<domain or *>/<robot>/<topic>/**`` so that the type hash need not be known. The simulated
robot's own services (``sim/reset``, ``sim/status``) are Zenoh queryables under
``<robot>/sim/...``; a real robot has none.
"""

from __future__ import annotations

import re

from cprim.pipeline.logs import ros2
from cprim.services.errors import InvalidArgumentError

#: Topics, relative to the robot's namespace.
WRENCH = "ft_sensor/wrench"
POSE = "tcp_pose"
TEACH = "teach/events"
COMMAND = "impedance/command"
#: The ROS 2 type of each topic.
TOPIC_TYPES: dict[str, str] = {
    WRENCH: ros2.WRENCH_STAMPED,
    POSE: ros2.POSE_STAMPED,
    TEACH: ros2.TEACH_EVENT,
    COMMAND: ros2.IMPEDANCE_COMMAND,
}
#: The ROS 2 type of version 2 of the commands, on the same topic as version 1: its key
#: differs in the type chunk, and ``*/<robot>/impedance/command/**`` matches both.
COMMAND_V2_TYPE = ros2.IMPEDANCE_COMMAND_V2
#: rmw_zenoh's type-hash chunk for a type without a computed RIHS01 hash.
NO_TYPE_HASH = "TypeHashNotSupported"
_ROBOT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def check_robot(robot: str) -> str:
    """Return ``robot`` if it is a ROS name token (a namespace of one chunk).

    Raises
    ------
    InvalidArgumentError
        Naming the value, if it is empty or has characters other than letters, digits and
        underscores (or starts with a digit).
    """
    if not _ROBOT.match(robot):
        raise InvalidArgumentError(
            f"invalid robot name {robot!r}: letters, digits and underscores, not starting "
            "with a digit"
        )
    return robot


def _dds_type_name(ros_type: str) -> str:
    package, interface, name = ros_type.split("/")
    return f"{package}::{interface}::dds_::{name}_"


def publish_key(robot: str, topic: str, domain: int = 0, ros_type: str | None = None) -> str:
    """The rmw_zenoh key a robot's ``topic`` is published on.

    ``ros_type`` is the topic's own type by default (:data:`COMMAND_V2_TYPE` for the 6-D
    commands).
    """
    ros_type = ros_type or TOPIC_TYPES[topic]
    return f"{domain}/{check_robot(robot)}/{topic}/{_dds_type_name(ros_type)}/{NO_TYPE_HASH}"


def subscribe_key(robot: str, topic: str) -> str:
    """The key expression that matches ``topic`` of ``robot`` in any domain, with any hash."""
    return f"*/{check_robot(robot)}/{topic}/**"


def reset_key(robot: str) -> str:
    """The simulated robot's ``reset`` queryable: put the tool at rest at a start."""
    return f"{check_robot(robot)}/sim/reset"


def status_key(robot: str) -> str:
    """The simulated robot's ``status`` queryable: scene, true position, distance to goal."""
    return f"{check_robot(robot)}/sim/status"


__all__ = [
    "COMMAND",
    "COMMAND_V2_TYPE",
    "POSE",
    "TEACH",
    "TOPIC_TYPES",
    "WRENCH",
    "check_robot",
    "publish_key",
    "reset_key",
    "status_key",
    "subscribe_key",
]
