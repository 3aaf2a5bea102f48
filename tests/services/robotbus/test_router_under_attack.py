"""The deployed router in a process of its own under attack: refused sessions and a flood of
forged commands leave its memory bounded, and it still serves the fleet afterwards.

Measured on the development machine (2 cores, loaded): 26 MB at start; 600 refused
sessions (no credentials, no user over TLS, a wrong password) took it to 28 MB; 100,000
forged commands from an authenticated robot, none delivered, to 29 MB.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import psutil
import pytest
from helpers import wait_until

from cprim.services.errors import ConfigError
from cprim.services.robotbus import keys
from cprim.services.robotbus.messages import (
    CommandMode,
    ImpedanceCommand,
    deserialize_command,
    serialize_command,
)
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import RmwPublisher, open_session

HERE = Path(__file__).resolve().parent
ROBOT = "robot_7"
OTHER = "robot_8"
REFUSED_ROUNDS = 30
FORGED = 20_000
#: Growth of the router's RSS allowed over the whole attack (measured: about 3 MB).
RSS_GROWTH_BOUND_MB = 32.0


def command(execution_id: str) -> bytes:
    return serialize_command(
        ImpedanceCommand(
            1, "base", CommandMode.HOLD, (0.0, 0.0, 0.05), (0.0,) * 9, (0.0,) * 9, execution_id
        )
    )


@pytest.fixture
def router_process(fleet_secrets):
    if not (fleet_secrets.tls / "router.pem").is_file():
        pytest.skip("no openssl command to make the test certificates")
    process = subprocess.Popen(
        [sys.executable, str(HERE / "router_helpers.py"), str(fleet_secrets.folder)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    endpoint = process.stdout.readline().strip()
    assert endpoint.startswith("tls/localhost:"), endpoint
    yield endpoint, psutil.Process(process.pid)
    assert process.stdin is not None
    process.stdin.close()
    assert process.wait(30) == 0


def test_refused_sessions_and_forged_commands_leave_the_router_bounded_and_serving(
    router_process, fleet_secrets
):
    endpoint, router = router_process

    def rss_mb() -> float:
        return float(router.memory_info().rss) / 2**20

    ca = fleet_secrets.tls / "ca.pem"
    start_mb = peak_mb = rss_mb()
    wrong = BusSecurity(user="robot", password="not-the-password", tls_root_ca=ca)  # noqa: S106
    attempts = [None, BusSecurity(tls_root_ca=ca), wrong]  # no TLS, no user, a wrong password
    for _ in range(REFUSED_ROUNDS):
        for security in attempts:
            with pytest.raises(ConfigError):
                open_session("client", [], [endpoint], security).close()
        peak_mb = max(peak_mb, rss_mb())

    received: list[str] = []
    sessions = [
        open_session("client", [], [endpoint], fleet_secrets.security(role, tls=True))
        for role in ("robot", "robot", "ingest", "executor")
    ]
    target, attacker, observer, executor = sessions
    try:
        target.declare_subscriber(
            keys.subscribe_key(ROBOT, keys.COMMAND),
            lambda sample: received.append(
                deserialize_command(sample.payload.to_bytes()).execution_id
            ),
        )
        markers: list[bytes] = []
        observer.declare_subscriber(
            keys.subscribe_key(OTHER, keys.TEACH), lambda s: markers.append(s.payload.to_bytes())
        )
        forged = RmwPublisher(attacker, keys.publish_key(ROBOT, keys.COMMAND), os.urandom(16))
        marker = RmwPublisher(attacker, keys.publish_key(OTHER, keys.TEACH), os.urandom(16))
        wait_until(lambda: forged.matched and marker.matched, what="the attacker's subscribers")
        payload = command("forged")
        for index in range(FORGED):
            forged.put(payload)
            if index % 2000 == 0:
                peak_mb = max(peak_mb, rss_mb())
        marker.put(b"\x00\x01\x00\x00")  # after every forgery on the same link
        wait_until(lambda: markers, what="the attacker's marker at the observer")
        legitimate = RmwPublisher(executor, keys.publish_key(ROBOT, keys.COMMAND), os.urandom(16))
        wait_until(lambda: legitimate.matched, what="the executor to see the robot")
        legitimate.put(command("executor-1"))
        wait_until(lambda: received, what="the executor's command at the robot")
        peak_mb = max(peak_mb, rss_mb())
    finally:
        for session in sessions:
            session.close()
    assert received == ["executor-1"]
    assert peak_mb - start_mb < RSS_GROWTH_BOUND_MB, (start_mb, peak_mb)
