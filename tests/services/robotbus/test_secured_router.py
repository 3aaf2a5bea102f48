"""A secured fleet, with real Zenoh sessions on loopback and the fleet's own router config.

The router (``deploy/zenohd/router.json5``, see conftest) refuses sessions without the
fleet's credentials; of those it lets in, only the executor's identity commands robots, and
only robots' state reaches the ingest. "Did not arrive" is decided on observable order, not
on a timeout: the attacker follows its forgery with a marker it is allowed to send; once the
router's witness has routed the marker, the forgery was dropped or is queued ahead of the
legitimate message sent next, so when the legitimate one has arrived the forgery would have
too.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
import zenoh
from helpers import wait_until
from mcap.reader import make_reader

from cprim.pipeline.logs import ros2
from cprim.services.errors import ConfigError
from cprim.services.ingest.service import Ingest
from cprim.services.ingest.settings import load_settings
from cprim.services.robotbus import keys
from cprim.services.robotbus.messages import (
    CommandMode,
    ImpedanceCommand,
    decode_wrench,
    deserialize_command,
    serialize_command,
)
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import RmwPublisher, open_session

ROBOT = "robot_7"
OTHER = "robot_8"


def command(execution_id: str) -> bytes:
    """A valid HOLD command in the robot's frame, marked by its execution id."""
    return serialize_command(
        ImpedanceCommand(
            stamp_ns=time.time_ns(),
            frame_id="base",
            mode=CommandMode.HOLD,
            setpoint_m=(0.0, 0.0, 0.05),
            stiffness_n_m=(0.0,) * 9,
            damping_n_s_m=(0.0,) * 9,
            execution_id=execution_id,
        )
    )


def wrench(frame_id: str, force_z_n: float) -> bytes:
    """A valid ``WrenchStamped``, marked by its frame id."""
    return ros2.serialize_wrench_stamped(
        time.time_ns(), frame_id, np.array([0.0, 0.0, force_z_n]), np.zeros(3)
    )


def client(router, security: BusSecurity | None) -> zenoh.Session:
    return open_session("client", [], [router.endpoint], security)


def publisher(session: zenoh.Session, robot: str, topic: str) -> RmwPublisher:
    return RmwPublisher(session, keys.publish_key(robot, topic), os.urandom(16))


def test_a_session_without_the_fleets_credentials_is_refused(router, fleet_secrets):
    wrong = BusSecurity(user="robot", password="not-the-password")  # noqa: S106
    stranger = BusSecurity(user="visitor", password=fleet_secrets.passwords["robot"])
    for security, presented in ((None, ""), (wrong, "user robot"), (stranger, "user visitor")):
        with pytest.raises(ConfigError) as refused:
            client(router, security)
        message = str(refused.value)
        assert router.endpoint in message
        assert "\n" not in message
        assert presented in message
        for password in (*fleet_secrets.passwords.values(), "not-the-password"):
            assert password not in message
    session = client(router, fleet_secrets.security("robot", tls=False))
    session.close()


def test_only_the_executors_identity_commands_a_robot(router, fleet_secrets):
    router.witness("*/*/ft_sensor/wrench/**")
    received: list[str] = []
    target = client(router, fleet_secrets.security("robot", tls=False))
    attacker = client(router, fleet_secrets.security("robot", tls=False))  # another robot
    executor = client(router, fleet_secrets.security("executor", tls=False))
    try:
        target.declare_subscriber(
            keys.subscribe_key(ROBOT, keys.COMMAND),
            lambda sample: received.append(
                deserialize_command(sample.payload.to_bytes()).execution_id
            ),
        )
        forged = publisher(attacker, ROBOT, keys.COMMAND)
        marker = publisher(attacker, OTHER, keys.WRENCH)
        wait_until(lambda: forged.matched, what="the attacker to see the robot's subscriber")
        wait_until(lambda: marker.matched, what="the attacker to see the witness")
        for _ in range(5):
            forged.put(command("forged"))
        marker.put(wrench("marker", 1.0))
        wait_until(lambda: router.seen, what="the router to route the attacker's marker")
        legitimate = publisher(executor, ROBOT, keys.COMMAND)
        wait_until(lambda: legitimate.matched, what="the executor to see the robot's subscriber")
        legitimate.put(command("executor-1"))
        wait_until(lambda: received, what="the executor's command at the robot")
        assert received == ["executor-1"]
    finally:
        for session in (target, attacker, executor):
            session.close()


def _recorded_wrench_frames(data_dir) -> list[str]:
    frames = []
    for path in sorted(data_dir.glob(f"{ROBOT}/*.mcap")):
        with path.open("rb") as stream:
            for _schema, channel, message in make_reader(stream).iter_messages():
                if "/ft_sensor/wrench" in channel.topic:
                    frames.append(decode_wrench(message.data).frame_id)
    return frames


def test_only_robots_publish_the_state_the_ingest_records(router, fleet_secrets, tmp_path):
    router.witness("*/*/impedance/command/**")
    ingest_security = fleet_secrets.security("ingest", tls=False)
    settings = load_settings(
        data_dir=tmp_path / "data",
        mode="client",
        listen=[],
        connect=[router.endpoint],
        keys=["*/robot_$*/ft_sensor/wrench/**", "*/robot_$*/tcp_pose/**"],  # as compose
        zenoh_user=ingest_security.user,
        zenoh_password_file=fleet_secrets.folder / "ingest.password",
    )
    ingest = Ingest(settings)
    ingest.start()
    robot = client(router, fleet_secrets.security("robot", tls=False))
    executor = client(router, fleet_secrets.security("executor", tls=False))
    try:
        forged = publisher(executor, ROBOT, keys.WRENCH)
        marker = publisher(executor, OTHER, keys.COMMAND)
        wait_until(lambda: forged.matched, what="the executor to see the ingest's subscriber")
        wait_until(lambda: marker.matched, what="the executor to see the witness")
        for _ in range(5):
            forged.put(wrench("forged", 99.0))
        marker.put(command("marker"))
        wait_until(lambda: router.seen, what="the router to route the executor's marker")
        state = publisher(robot, ROBOT, keys.WRENCH)
        wait_until(lambda: state.matched, what="the robot to see the ingest's subscriber")
        for index in range(3):
            state.put(wrench("base", float(index)))
        wait_until(lambda: ingest.stats().total >= 3, what="the ingest to record the robot's state")
    finally:
        for session in (robot, executor):
            session.close()
        ingest.stop()
    assert _recorded_wrench_frames(tmp_path / "data") == ["base", "base", "base"]
