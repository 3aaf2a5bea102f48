"""The simulated robot's Zenoh side: what a ROS 2 robot on rmw_zenoh declares, plus its services.

:class:`RobotBus` opens one session (peer listening on explicit endpoints, or client;
multicast scouting off: :func:`services.robotbus.session.open_session`) and declares

- three publishers with rmw_zenoh's attachment (sequence number, source timestamp, GID) on
  the rmw_zenoh keys ``0/<robot>/<topic>/<dds type>/TypeHashNotSupported`` of
  ``ft_sensor/wrench`` (``WrenchStamped``), ``tcp_pose`` (``PoseStamped``) and
  ``teach/events`` (``cprim_msgs/TeachEvent``); each has its own GID, the first 16 bytes of
  ``sha256("<robot>/<topic>")`` (:func:`publisher_gid`);
- the subscriber of ``*/<robot>/impedance/command/**`` (any domain, any type hash), whose
  callback hands each payload to the :class:`~services.sim.robot_control.CommandInbox`;
- the ``<robot>/sim/reset`` and ``<robot>/sim/status`` queryables
  (:class:`~services.sim.robot_services.RobotServices`).

The publishers use congestion control BLOCK (DROP silently loses samples under saturation:
docs/decisions.md#publishers-block-instead-of-dropping), so a slow subscriber slows the loop
down rather than losing state.
"""

from __future__ import annotations

import hashlib
import logging
from collections.abc import Callable
from typing import Protocol

import zenoh

from cprim.services.robotbus import keys
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import Mode, RmwPublisher, check_endpoints, open_session
from cprim.services.sim.robot_services import RobotServices, ServedRobot
from cprim.services.sim.streaming import StateMessages

logger = logging.getLogger("cprim.sim.robot")


class CommandInbox(Protocol):
    """Where the subscriber hands each command payload (on Zenoh's threads; never raises)."""

    def receive(self, payload: bytes) -> None:
        """Decode, check and keep one command."""


def publisher_gid(robot: str, topic: str) -> bytes:
    """The 16-byte GID of a robot's publisher: the first bytes of sha256(robot/topic)."""
    return hashlib.sha256(f"{robot}/{topic}".encode()).digest()[:16]


class RobotBus:
    """A robot's session and declarations (module docstring).

    Parameters
    ----------
    robot
        The robot's name (its namespace), already checked.
    mode, listen, connect
        Peer or client; endpoints to listen on (peer mode) and to connect to.
    security
        The credentials the session presents (none: an open bus, e.g. loopback).

    Raises
    ------
    InvalidArgumentError
        If an endpoint does not look like one (``tcp/127.0.0.1:7447``).
    """

    def __init__(
        self,
        robot: str,
        mode: Mode,
        listen: list[str],
        connect: list[str],
        security: BusSecurity | None = None,
    ) -> None:
        self.robot = robot
        self.security = security
        self.mode = mode
        self.listen = check_endpoints(list(listen), "listen")
        self.connect = check_endpoints(list(connect), "connect")
        self._session: zenoh.Session | None = None
        self._closers: list[Callable[[], None]] = []
        self._inbox: CommandInbox | None = None

    def open(self, inbox: CommandInbox, served: ServedRobot) -> None:
        """Open the session and declare everything.

        Raises
        ------
        ConfigError
            If Zenoh refuses the session (an endpoint in use or not resolvable).
        """
        session = open_session(self.mode, self.listen, self.connect, self.security)
        self._session = session
        self._inbox = inbox
        try:
            self._wrench, self._pose, self._teach = (
                RmwPublisher(
                    session, keys.publish_key(self.robot, topic), publisher_gid(self.robot, topic)
                )
                for topic in (keys.WRENCH, keys.POSE, keys.TEACH)
            )
            self._closers = [p.undeclare for p in (self._wrench, self._pose, self._teach)]
            subscriber = session.declare_subscriber(
                keys.subscribe_key(self.robot, keys.COMMAND), self._on_command
            )
            self._closers.append(subscriber.undeclare)
            self._closers.append(RobotServices(session, served).undeclare)
        except BaseException:
            self.close()
            raise

    def _on_command(self, sample: zenoh.Sample) -> None:
        try:
            assert self._inbox is not None
            self._inbox.receive(sample.payload.to_bytes())
        except Exception:
            logger.exception("sim robot: command callback failed")

    def put_state(self, messages: StateMessages) -> None:
        """Publish one sample of the state (wrench, then pose)."""
        self._wrench.put(messages.wrench)
        self._pose.put(messages.pose)

    def put_event(self, payload: bytes) -> None:
        """Publish one teach event (CDR)."""
        self._teach.put(payload)

    @property
    def teach_matched(self) -> bool:
        """Whether someone subscribes to the teach events (e.g. a recorder)."""
        return self._session is not None and self._teach.matched

    def close(self) -> None:
        """Undeclare everything and close the session (idempotent)."""
        for closer in reversed(self._closers):
            closer()
        self._closers = []
        if self._session is not None:
            self._session.close()  # type: ignore[no-untyped-call]
            self._session = None


__all__ = ["RobotBus", "publisher_gid"]
