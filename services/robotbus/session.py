"""Zenoh sessions of the robot bus, and a publisher that attaches what rmw_zenoh attaches.

A session is a peer listening on explicit endpoints (a peer without ``listen/endpoints``
listens on every interface; an empty list listens nowhere) or a client of a router, with
multicast scouting off, connecting to explicit endpoints (docs/contracts.md#zenoh-sessions:
config values are JSON5 strings), presenting the credentials of
:mod:`services.robotbus.security` if any. Peers connected to a common peer do not route for
each other: whoever must reach a robot connects to the robot's own endpoint (or everyone
uses a router).
"""

from __future__ import annotations

import json
import re
import time
from typing import Any, Literal

import zenoh

from cprim.services.errors import ConfigError, InvalidArgumentError
from cprim.services.robotbus.attachment import GID_SIZE
from cprim.services.robotbus.attachment import encode as rmw_attachment
from cprim.services.robotbus.security import BusSecurity

Mode = Literal["peer", "client"]
_ENDPOINT = re.compile(r"[a-z][a-z0-9-]*/\S+\Z")
_RUST_LOCATION = re.compile(r"\s+at /\S+:\d+\.?")


def zenoh_message(exc: BaseException) -> str:
    """A Zenoh error as one line, without the Rust source locations."""
    return " ".join(_RUST_LOCATION.sub("", str(exc)).split())


def check_endpoints(endpoints: list[str], what: str) -> list[str]:
    """Return ``endpoints`` if each looks like a Zenoh endpoint (``tcp/127.0.0.1:7447``).

    Raises
    ------
    InvalidArgumentError
        Naming ``what`` and the first bad endpoint.
    """
    for endpoint in endpoints:
        if not _ENDPOINT.match(endpoint):
            raise InvalidArgumentError(
                f"invalid {what} endpoint {endpoint!r}: expected e.g. tcp/127.0.0.1:7447"
            )
    return endpoints


def zenoh_config(
    mode: Mode, listen: list[str], connect: list[str], security: BusSecurity | None = None
) -> zenoh.Config:
    """The configuration of a session on explicit endpoints, multicast scouting off.

    ``security``: the credentials it presents (:mod:`services.robotbus.security`).
    """
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    if mode == "peer":
        config.insert_json5("listen/endpoints", json.dumps(listen))
    config.insert_json5("connect/endpoints", json.dumps(connect))
    config.insert_json5("scouting/multicast/enabled", "false")
    if security is not None:
        security.apply(config)
    return config


def open_config(
    config: zenoh.Config, endpoints: list[str], security: BusSecurity | None
) -> zenoh.Session:
    """Open a session from ``config``; a refusal is one line naming the endpoints.

    Raises
    ------
    ConfigError
        If Zenoh refuses it; with credentials the line says which were presented (a router
        that refuses them closes the connection, which Zenoh reports as unreachable).
    """
    zenoh.init_log_from_env_or("error")
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        where = ", ".join(endpoints) or "(none)"
        presented = f" (presenting {security.describe()})" if security and security.enabled else ""
        raise ConfigError(f"zenoh session on {where}: {zenoh_message(exc)}{presented}") from None


def open_session(
    mode: Mode, listen: list[str], connect: list[str], security: BusSecurity | None = None
) -> zenoh.Session:
    """Open a session (see :func:`zenoh_config`).

    Raises
    ------
    ConfigError
        If Zenoh refuses it (an endpoint in use or not resolvable, a router not reachable
        in client mode, credentials refused); the message names the endpoints.
    """
    check_endpoints(listen, "listen")
    check_endpoints(connect, "connect")
    return open_config(zenoh_config(mode, listen, connect, security), listen + connect, security)


class RmwPublisher:
    """A publisher on one key that numbers its samples and attaches them as rmw_zenoh does.

    Parameters
    ----------
    session
        The open session.
    key
        The key to publish on (:func:`services.robotbus.keys.publish_key`).
    gid
        The publisher's 16-byte GID.
    """

    def __init__(self, session: zenoh.Session, key: str, gid: bytes) -> None:
        if len(gid) != GID_SIZE:
            raise InvalidArgumentError(f"a GID has {GID_SIZE} bytes, not {len(gid)}")
        self.key = key
        self._gid = gid
        self._publisher = session.declare_publisher(
            key, congestion_control=zenoh.CongestionControl.BLOCK
        )
        self.sequence_number = 0

    def put(self, payload: bytes) -> None:
        """Publish one CDR payload with the next sequence number and the system time."""
        attachment = rmw_attachment(self.sequence_number, time.time_ns(), self._gid)
        self._publisher.put(payload, attachment=attachment)
        self.sequence_number += 1

    @property
    def matched(self) -> bool:
        """Whether a subscriber matches the key now (Zenoh's matching status)."""
        status: Any = self._publisher.matching_status  # a MatchingStatus (the stub says bool)
        return bool(status.matching)

    def undeclare(self) -> None:
        """Stop publishing."""
        self._publisher.undeclare()  # type: ignore[no-untyped-call]


__all__ = [
    "GID_SIZE",
    "Mode",
    "RmwPublisher",
    "check_endpoints",
    "open_config",
    "open_session",
    "zenoh_config",
    "zenoh_message",
]
