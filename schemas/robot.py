"""The one rule for robot names, wherever a name enters (API, file metadata, import, ingest).

A robot's name is its ROS 2 namespace without the leading slash: one or more ROS name tokens
(letters, digits and underscores, not starting with a digit) joined by ``/``, e.g.
``robot_7`` or ``fleet/robot_7``; at most :data:`MAX_ROBOT_NAME_LENGTH` characters. Names
become Zenoh key chunks, MCAP topics (``/<robot>/tcp_pose``) and a directory name
(:func:`robot_dirname`: ``fleet/robot_7`` -> ``fleet__robot_7``; ROS names never hold
``__``, so the mapping is one to one and the directory never leaves its parent).
"""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import Field

#: Longest robot name, characters (a directory name stays far below 255 bytes).
MAX_ROBOT_NAME_LENGTH = 64
#: The pattern of a robot name (with :data:`MAX_ROBOT_NAME_LENGTH`).
ROBOT_NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$"
_ROBOT_NAME = re.compile(ROBOT_NAME_PATTERN)
#: What the rule says, for messages.
ROBOT_NAME_RULE = (
    "ROS name tokens (letters, digits, underscores, not starting with a digit) joined by '/', "
    f"at most {MAX_ROBOT_NAME_LENGTH} characters"
)

RobotName = Annotated[
    str,
    Field(pattern=ROBOT_NAME_PATTERN, min_length=1, max_length=MAX_ROBOT_NAME_LENGTH),
]


def robot_name_problem(name: str) -> str | None:
    """Why ``name`` is not a robot name (one line naming it), or ``None`` if it is one."""
    if len(name) > MAX_ROBOT_NAME_LENGTH:
        return (
            f"robot name {name[:20]!r}... is {len(name)} characters long; "
            f"at most {MAX_ROBOT_NAME_LENGTH}"
        )
    if not _ROBOT_NAME.match(name):
        return f"invalid robot name {name!r}: {ROBOT_NAME_RULE}"
    return None


def check_robot_name(name: str) -> str:
    """Return ``name`` if it is a robot name. Raises ``ValueError`` saying why not."""
    problem = robot_name_problem(name)
    if problem is not None:
        raise ValueError(problem)
    return name


def robot_dirname(name: str) -> str:
    """The directory of a (checked) robot name: ``fleet/robot_7`` -> ``fleet__robot_7``."""
    return check_robot_name(name).replace("/", "__")


__all__ = [
    "MAX_ROBOT_NAME_LENGTH",
    "ROBOT_NAME_PATTERN",
    "ROBOT_NAME_RULE",
    "RobotName",
    "check_robot_name",
    "robot_dirname",
    "robot_name_problem",
]
