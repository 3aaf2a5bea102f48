"""Which robots are executing a primitive, so that the ingest does not record them unasked.

A robot is *executing* while it follows an executor's ``impedance/command`` stream: from an
``IMPEDANCE`` command until the run's ``HOLD`` (the executor ends every run with three), or
until ``hold_s`` after the last command if the HOLD never comes (an executor that died; the
robot holds by itself after its own timeout). The ingest watches the commands on
``command_keys`` (``*/**/impedance/command/**``) and, unless ``record_executing`` is set,
leaves out the state samples (wrench, pose) of an executing robot: an execution is not a
demonstration, and a cell that executes all day would otherwise fill the disk with it.
Teach events are always recorded.

Both versions of the command count (``cprim_msgs/msg/ImpedanceCommand`` and, on the same
topic under its own type's key, ``ImpedanceCommandV2`` of a 6-D primitive): the version is
read from the bytes (:func:`~services.robotbus.messages.command_version`), then the payload
is decoded as that version; one that does not decode as either is ``bad_command``.

The secured routers that ``provision`` writes let the ingest receive the commands
(docs/contracts.md#security); on a router that does not, Zenoh drops the subscription
without an error, the watch sees no command, and every robot is recorded, as without it.

Times are the ingest's receive times (ns since the epoch), the clock both streams share.
"""

from __future__ import annotations

import threading
from collections import Counter
from typing import Any

from cprim.pipeline.logs import ros2
from cprim.services.ingest.errors import BadKeyError
from cprim.services.ingest.keys import KeyParser
from cprim.services.robotbus.messages import COMMAND_V2, command_version

#: The executor's command topic and its type (docs/contracts.md#topics-and-messages).
COMMAND_TOPIC = "impedance/command"
#: Default subscriptions of the watch: any domain, namespace and type hash.
DEFAULT_COMMAND_KEYS: tuple[str, ...] = ("*/**/impedance/command/**",)
_MODE_HOLD = 0
_NS_PER_S = 1_000_000_000


class ExecutionWatch:
    """Robots executing now, from the commands they are sent (module docstring).

    Parameters
    ----------
    hold_s
        How long after its last ``IMPEDANCE`` command a robot counts as executing if no
        ``HOLD`` follows, seconds.
    namespace_depth
        As the ingest's key parser (:mod:`services.ingest.keys`).
    """

    def __init__(self, hold_s: float, namespace_depth: int = 1) -> None:
        self._hold_ns = int(hold_s * _NS_PER_S)
        self._parser = KeyParser({COMMAND_TOPIC: ros2.IMPEDANCE_COMMAND}, namespace_depth)
        self._robots: dict[str, str | None] = {}
        self._until_ns: dict[str, int] = {}
        self._lock = threading.Lock()
        self.commands: Counter[str] = Counter()
        self.skipped: Counter[str] = Counter()

    def _robot(self, key: str) -> str | None:
        robot = self._robots.get(key, "")
        if robot == "":
            try:
                parsed = self._parser.parse(key)
                robot = parsed.robot if parsed.topic == COMMAND_TOPIC else None
            except BadKeyError:  # names no robot's command: nothing to watch, nothing recorded
                robot = None
            if len(self._robots) < 10_000:
                self._robots[key] = robot
        return robot

    def command(self, key: str, payload: bytes, receive_ns: int) -> bool:
        """Note one command sample (a Zenoh callback).

        Returns ``False`` if it is a robot's command that does not decode (it is ignored;
        the recorder counts it as ``bad_command``), else ``True``.
        """
        robot = self._robot(key)
        if robot is None:
            return True
        try:
            version = command_version(payload)
            msgtype = ros2.IMPEDANCE_COMMAND_V2 if version == COMMAND_V2 else ros2.IMPEDANCE_COMMAND
            message: Any = ros2.typestore().deserialize_cdr(payload, msgtype)
            mode = int(message.mode)
        except Exception:  # noqa: BLE001 - rosbags raises several types on bad bytes
            return False
        with self._lock:
            self.commands[robot] += 1
            if mode == _MODE_HOLD:
                self._until_ns.pop(robot, None)
            else:
                self._until_ns[robot] = receive_ns + self._hold_ns
        return True

    def executing(self, robot: str, receive_ns: int) -> bool:
        """Whether ``robot`` is executing at ``receive_ns``; counts the sample left out if so."""
        until = self._until_ns.get(robot)
        if until is None or receive_ns > until:
            return False
        with self._lock:
            self.skipped[robot] += 1
        return True


__all__ = ["COMMAND_TOPIC", "DEFAULT_COMMAND_KEYS", "ExecutionWatch"]
