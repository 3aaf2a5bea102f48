"""The peg robot (`cprim sim robot --scene peg-...`) on loopback: reset with a tilt, status
with the angle to the goal, the full wrench and orientation, and version-1 commands that
hold the orientation."""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
import zenoh
from harness.launch import free_port
from helpers import wait_until

from cprim.pipeline.logs import ros2
from cprim.services.robotbus import keys, pose_law
from cprim.services.robotbus.messages import CommandMode, ImpedanceCommand, serialize_command
from cprim.services.robotbus.session import open_session
from cprim.services.sim.params import RobotParams
from cprim.services.sim.peg_scenes import PEG_SCENES
from cprim.services.sim.robot_peg import PegRobot

ROBOT = "peg_robot"


@contextmanager
def running_peg(scene: str = "peg-chamfer") -> Iterator[tuple[PegRobot, zenoh.Session]]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    robot = PegRobot(ROBOT, scene, params=RobotParams(real_time_factor=2.0), listen=[endpoint])
    robot.open()
    robot.start()
    session = open_session("peer", [], [endpoint])
    try:
        wait_until(session.info.peers_zid, what="a connection to the robot")
        yield robot, session
    finally:
        session.close()
        robot.close()


def query(session: zenoh.Session, key: str, body: dict | None = None) -> dict:
    payload = None if body is None else json.dumps(body).encode()
    (reply,) = list(session.get(key, payload=payload, timeout=5.0))
    if reply.ok is None:
        return {"refused": json.loads(reply.err.payload.to_bytes())}
    return json.loads(reply.ok.payload.to_bytes())


@pytest.mark.parametrize("scene", sorted(PEG_SCENES))
def test_reset_with_a_tilt_and_the_status(scene):
    tilt = pose_law.exp([np.radians(6.0), 0.0, 0.0])
    with running_peg(scene) as (_robot, session):
        poses = []
        subscriber = session.declare_subscriber(keys.subscribe_key(ROBOT, keys.POSE), poses.append)
        start = [0.0, 0.0, 0.06] if scene != "plate-tilted" else [0.0, 0.0, 0.03]
        reply = query(
            session,
            keys.reset_key(ROBOT),
            {"start_m": start, "orientation_xyzw": tilt.tolist()},
        )
        assert reply["scene"] == scene
        assert reply["tilt_deg"] == pytest.approx(
            6.0 if scene != "plate-tilted" else reply["tilt_deg"]
        )
        status = query(session, keys.status_key(ROBOT))
        wait_until(lambda: len(poses) > 3, what="poses")
        subscriber.undeclare()
    assert status["command_versions"] == [1, 2]
    assert status["mode"] == "idle"
    assert 0.0 <= status["angle_to_goal_deg"] <= status["tilt_deg"] + 1e-9
    if scene == "peg-chamfer":
        assert status["angle_to_goal_deg"] == pytest.approx(6.0, abs=1e-6)
        assert status["distance_to_goal_m"] > 0.02
    batch = ros2.decode_stamped([poses[-1].payload.to_bytes()], ros2.POSE_STAMPED)
    orientation = batch.values[0][3:7]
    # The pose is the tool origin's (the sensor, 60 mm up the peg) with orientation noise.
    assert pose_law.angle_between(orientation, np.array(status["orientation_xyzw"])) < 0.01
    np.testing.assert_allclose(batch.values[0][:3], status["position_m"], atol=5e-4)


def test_a_bad_reset_names_its_field():
    with running_peg() as (_robot, session):
        bad = query(
            session,
            keys.reset_key(ROBOT),
            {"random": {"count": 2, "seed": 0, "index": 0}, "orientation_xyzw": [0, 0, 0, 1]},
        )
        other = query(session, keys.reset_key(ROBOT), {"start_m": [0, 0, 0.06], "scene": "funnel"})
    assert bad["refused"]["field"] == "orientation_xyzw"
    assert other["refused"]["field"] == "scene"


def test_a_version_1_command_holds_the_orientation():
    # A 3-D executor's command pushes the tilted peg down onto the chamfer. The contact's
    # 0.02-0.05 N m turns a peg that is not held upright (with the rotational stiffness at 0
    # this test measured 8 -> 2.3 degrees in the second); the held orientation (10 N m/rad)
    # yields at most 0.05 / 10 rad = 0.3 degrees. 1 degree is that bound with margin.
    tilt_deg = 8.0
    tilt = pose_law.exp([np.radians(tilt_deg), 0.0, 0.0])
    with running_peg() as (_robot, session):
        reply = query(
            session,
            keys.reset_key(ROBOT),
            {"start_m": [0.0, 0.0025, 0.045], "orientation_xyzw": tilt.tolist()},
        )
        x, y, z = reply["position_m"]
        publisher = session.declare_publisher(keys.publish_key(ROBOT, keys.COMMAND))
        k, d = 500.0, 30.0
        stiff = (k, 0.0, 0.0, 0.0, k, 0.0, 0.0, 0.0, k)
        damp = (d, 0.0, 0.0, 0.0, d, 0.0, 0.0, 0.0, d)
        command = ImpedanceCommand(
            0, "base", CommandMode.IMPEDANCE, (x, y, z - 0.01), stiff, damp, "v1"
        )
        for _ in range(3):
            publisher.put(serialize_command(command))

        def pressed() -> bool:
            publisher.put(serialize_command(command))  # within the command timeout
            return query(session, keys.status_key(ROBOT))["position_m"][2] < z - 0.001

        wait_until(pressed, what="the tool pushed down")
        since_ns = query(session, keys.status_key(ROBOT))["stamp_ns"]

        def pushed_for_a_second() -> bool:  # robot time: the chamfer has turned a free peg
            publisher.put(serialize_command(command))
            return query(session, keys.status_key(ROBOT))["stamp_ns"] > since_ns + 1_000_000_000

        wait_until(pushed_for_a_second, what="a second of pushing")
        status = query(session, keys.status_key(ROBOT))
        publisher.undeclare()
    assert status["mode"] == "impedance"
    assert status["command_version"] == 1
    assert status["rejected"] == {}
    assert abs(status["tilt_deg"] - tilt_deg) < 1.0, status["tilt_deg"]
