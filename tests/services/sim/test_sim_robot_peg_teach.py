"""The peg robot teaches over the bus: recorded by a real ingest, learned in 6-D.

``PegRobot`` with ``teach`` replays ``record_peg_demonstrations``' demonstrations on its
clock between teach events (:mod:`services.sim.robot_peg_teach`). Real Zenoh on loopback
(explicit endpoints, multicast off), the ingest's Python API, its MCAP files read back.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import zenoh
from harness.launch import free_port
from helpers import wait_until
from typer.testing import CliRunner

from cprim.pipeline.learn_6d import learn_6d
from cprim.pipeline.logs import read_demonstration, ros2
from cprim.pipeline.segmentation import cut_span
from cprim.pipeline.synthetic.person import HUMAN
from cprim.services.cli import app
from cprim.services.errors import SimulationError
from cprim.services.ingest.service import Ingest
from cprim.services.ingest.settings import load_settings
from cprim.services.registry import Catalog
from cprim.services.robotbus import keys, pose_law
from cprim.services.robotbus.messages import CommandMode, ImpedanceCommand, serialize_command
from cprim.services.robotbus.session import open_session
from cprim.services.sim.params import RobotParams, StyledTeacher
from cprim.services.sim.peg import PegCell
from cprim.services.sim.peg_scenes import build_peg_scene
from cprim.services.sim.peg_session import (
    PegPlan,
    record_peg_demonstrations,
    rotation_params_for,
)
from cprim.services.sim.robot_peg import PegRobot
from cprim.services.sim.robot_peg_state import PegReplay
from cprim.services.sim.robot_peg_status import peg_status

ROBOT = "peg_teacher"
SCENE = "peg-chamfer"
SEED = 3  # tests/services/sim/test_sim_peg.py learns this seed's offline files
DOWN = np.array([0.0, 0.0, -1.0])


def endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


def query(session: zenoh.Session, key: str, body: dict | None = None) -> dict:
    payload = None if body is None else json.dumps(body).encode()
    reply = wait_until(
        lambda: next(iter(session.get(key, payload=payload, timeout=5.0)), None),
        what=f"a reply on {key}",
    )
    if reply.ok is None:
        return {"refused": json.loads(reply.err.payload.to_bytes())}
    return json.loads(reply.ok.payload.to_bytes())


def hold_command() -> bytes:
    k, d = 500.0, 30.0
    return serialize_command(
        ImpedanceCommand(
            0,
            "base",
            CommandMode.HOLD,
            (0.0, 0.0, 0.06),
            tuple((k * np.eye(3)).ravel()),
            tuple((d * np.eye(3)).ravel()),
            "hold",
        )
    )


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two lines (sign ignored), degrees."""
    cosine = abs(float(a @ b)) / float(np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(min(1.0, cosine))))


def _recorded_segments(catalog_url: str) -> list:
    """Each teach-event span of the ingest's files, cut out of its file."""
    segments = []
    with Catalog(catalog_url) as catalog:
        for log in sorted(catalog.list(robot=ROBOT), key=lambda log: log.start_ns):
            events = catalog.teach_events(log.id)
            demo = read_demonstration(log.path).demonstration
            starts = [e.t_ns for e in events if e.event == "start"]
            stops = [e.t_ns for e in events if e.event == "stop"]
            assert [e.event for e in events] == ["start", "stop"] * len(starts)
            assert {e.label for e in events} == {SCENE}
            segments += [cut_span(demo, a, b) for a, b in zip(starts, stops, strict=True)]
    return segments


def test_taught_over_zenoh_recorded_by_the_ingest_and_learned_in_6d(tmp_path):
    robot_at = endpoint()
    # It waits for a subscriber of its teach events (an hour of robot time at most): until
    # the ingest connects it is teaching but has not begun.
    params = RobotParams(teach=2, seed=SEED, real_time_factor=20.0, teach_wait_s=3600.0)
    on_taught = []
    robot = PegRobot(
        ROBOT,
        SCENE,
        params=params,
        listen=[robot_at],
        on_taught=lambda taught: on_taught.append((taught, robot.status_in_loop())),
    )
    robot.open()
    robot.start()
    client = open_session("peer", [], [robot_at])
    settings = load_settings(data_dir=tmp_path / "data", listen=[], connect=[robot_at])
    ingest = Ingest(settings)
    try:
        waiting = query(client, keys.status_key(ROBOT))
        refused = query(client, keys.reset_key(ROBOT), {"start_m": [0.0, 0.0, 0.06]})
        publisher = client.declare_publisher(keys.publish_key(ROBOT, keys.COMMAND))
        wait_until(lambda: publisher.matching_status.matching, what="the robot's subscriber")
        publisher.put(hold_command())
        wait_until(
            lambda: query(client, keys.status_key(ROBOT))["rejected"].get("teaching") == 1,
            what="the command refused",
        )
        ingest.start()
        after = wait_until(
            lambda: (s := query(client, keys.status_key(ROBOT)))["mode"] == "idle" and s,
            what="the end of teaching",
        )
        publisher.put(hold_command())  # after the session it follows commands
        following = wait_until(
            lambda: (s := query(client, keys.status_key(ROBOT)))["mode"] == "hold" and s,
            what="the command followed",
        )
    finally:
        client.close()
        robot.close()
        ingest.stop()
    assert robot.error is None
    assert waiting["mode"] == "teaching"
    assert waiting["taught"] == 0
    assert waiting["teaching"]["count"] == 2
    assert waiting["teaching"]["demonstration"] is None
    assert "teaching" in refused["refused"]["error"]
    # At each demonstration's end (on the loop's thread): still teaching, counted.
    for index, (taught, status) in enumerate(on_taught):
        assert taught.index == index
        assert status["mode"] == "teaching"
        assert status["taught"] == index + 1
        assert status["teaching"]["computed"] >= index + 1
    assert after["taught"] == 2
    assert after["teaching"] is None
    assert after["rejected"] == {"teaching": 1}
    assert following["commands"] == 1

    recorded = _recorded_segments(settings.catalog_url)
    offline = record_peg_demonstrations(SCENE, tmp_path / "offline", count=2, seed=SEED)
    assert len(recorded) == 2
    for demo, (_path, run), taught in zip(recorded, offline, robot.taught, strict=True):
        truth = run.demonstration
        assert demo.orientation_xyzw is not None
        assert demo.torque_nm is not None
        # The same demonstration, sample for sample: start to stop brackets it exactly.
        assert len(demo.position_m) == len(truth.position_m)
        np.testing.assert_array_equal(demo.pose_t_ns - demo.pose_t_ns[0], truth.pose_t_ns)
        for k in (0, len(truth.position_m) // 2, -1):
            np.testing.assert_array_equal(demo.position_m[k], truth.position_m[k])
            np.testing.assert_array_equal(demo.orientation_xyzw[k], truth.orientation_xyzw[k])
            np.testing.assert_array_equal(demo.force_n[k], truth.force_n[k])
            np.testing.assert_array_equal(demo.torque_nm[k], truth.torque_nm[k])
        np.testing.assert_array_equal(demo.torque_nm, truth.torque_nm)
        assert taught.end == run.end
        assert taught.duration_s == pytest.approx(run.duration_s, abs=1e-9)
        assert taught.start_tilt_deg == run.start_tilt_deg
        assert taught.end_tilt_deg == run.end_tilt_deg

    scene = build_peg_scene(SCENE)
    record = learn_6d(
        recorded,
        reference_point_m=scene.peg.tip_in_tool_m,
        rotation_params=rotation_params_for(scene),
    )
    # As tests/services/sim/test_sim_peg.py finds for these files: the tip goes down, the
    # turn is the chamfer's (no angular direction) about both horizontal axes.
    assert record.schema_version == "2"
    assert _angle_deg(np.array(record.direction), DOWN) < 5.0
    rotation = record.rotation
    assert rotation is not None
    assert rotation.direction is None
    assert len(rotation.compliant_axes) == 2
    for axis in rotation.compliant_axes:
        assert _angle_deg(np.array(axis), DOWN) > 80.0
    assert rotation.reference_point_m == pytest.approx((0.0, 0.0, -0.06))


def test_a_person_teaches_the_demonstrations_cprim_sim_demonstrate_records(tmp_path):
    styled = StyledTeacher(HUMAN, {"max_duration_s": 60.0})
    offline = record_peg_demonstrations(SCENE, tmp_path, count=1, seed=5, teacher=styled)
    params = RobotParams(
        teach=1, seed=5, real_time_factor=50.0, teach_wait_s=0.0, exit_after_teach=True
    )
    robot = PegRobot(ROBOT, SCENE, params=params, teacher=styled, listen=[endpoint()])
    robot.open()
    try:
        robot.run()  # returns by itself after the demonstration and its pause
    finally:
        robot.close()
    ((_path, run),) = offline
    (taught,) = robot.taught
    assert taught.run is not None
    replayed = taught.run.demonstration
    np.testing.assert_array_equal(replayed.position_m, run.demonstration.position_m)
    np.testing.assert_array_equal(replayed.torque_nm, run.demonstration.torque_nm)
    assert taught.end == run.end
    assert robot.status_in_loop()["mode"] == "idle"


def test_the_cell_follows_the_replayed_samples_for_the_status(tmp_path):
    ((_path, run),) = record_peg_demonstrations(SCENE, tmp_path, count=1, seed=SEED)
    scene = build_peg_scene(SCENE)
    cell = PegCell(scene)
    replay = PegReplay(0, run, scene.peg.tip_in_tool_m, "base")
    demo = run.demonstration
    k = len(demo.position_m) // 2
    for _ in range(k + 1):
        replay.next_messages(0)
    replay.place(cell)
    np.testing.assert_allclose(cell.sensor_m, demo.position_m[k], atol=1e-12)
    assert pose_law.angle_between(cell.orientation_xyzw, demo.orientation_xyzw[k]) < 1e-9
    # The velocity of the tool origin: the replayed positions' difference over a period,
    # up to the turn's chord against its tangent: the lever u (60 mm) turned by theta = w dt
    # moves by theta x u - theta x (theta x u) / 2, so the tip's velocity plus w x u differs
    # from the difference quotient by at most |w|^2 |u| dt / 2 (twice that for the rest).
    period_s = (demo.pose_t_ns[k] - demo.pose_t_ns[k - 1]) / 1e9
    expected = (demo.position_m[k] - demo.position_m[k - 1]) / period_s
    status = peg_status(cell, scene)
    omega = np.array(status["angular_velocity_rad_s"])
    chord_m_s = float(omega @ omega) * scene.peg.length_m * period_s
    np.testing.assert_allclose(status["velocity_m_s"], expected, rtol=0.0, atol=chord_m_s)
    turn = pose_law.multiply(
        demo.orientation_xyzw[k], pose_law.conjugate(demo.orientation_xyzw[k - 1])
    )
    np.testing.assert_allclose(omega, pose_law.log(turn) / period_s, atol=1e-12)
    assert status["tilt_deg"] == pytest.approx(scene.tilt_deg(demo.orientation_xyzw[k]))


def test_the_command_teaches_a_peg_and_prints_a_line_per_demonstration():
    args = ["sim", "robot", "--scene", SCENE, "--robot", ROBOT, "--listen", endpoint()]
    args += ["--connect", endpoint(), "--teach", "1", "--teach-wait-s", "0"]
    args += ["--real-time-factor", "50", "--exit-after-teach"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, (result.stdout, result.stderr)
    lines = result.stdout.strip().splitlines()
    assert lines[1] == f"teaching 1 demonstration(s), label {SCENE}, at 50x real time"
    taught = [line for line in lines if line.startswith("demonstration 1/1")]
    assert len(taught) == 1, result.stdout
    # spread(0) starts 8 degrees tilted; the chamfer straightens it below 1 degree.
    assert taught[0].startswith(f"demonstration 1/1 ({SCENE}): goal after ")
    assert " mm from the goal, tilt 8.0 -> 0." in taught[0]
    assert lines[-1] == f"cprim sim robot: {ROBOT} stopped"


def test_a_demonstration_whose_physics_fails_is_skipped_without_its_events(monkeypatch):
    demonstrate = PegPlan.demonstrate

    def failing_first(plan, cell, **kwargs):
        if plan.index == 0:
            raise SimulationError("the simulation diverged (injected)")
        return demonstrate(plan, cell, **kwargs)

    monkeypatch.setattr(PegPlan, "demonstrate", failing_first)
    params = RobotParams(
        teach=2, seed=SEED, real_time_factor=50.0, teach_wait_s=0.0, exit_after_teach=True
    )
    listen = endpoint()
    robot = PegRobot(ROBOT, SCENE, params=params, listen=[listen])
    robot.open()
    client = open_session("peer", [], [listen])
    events = []
    try:
        client.declare_subscriber(
            keys.subscribe_key(ROBOT, keys.TEACH),
            lambda sample: events.append(sample.payload.to_bytes()),
        )
        wait_until(lambda: robot.bus.teach_matched, what="the robot to see the subscriber")
        robot.run()
        wait_until(lambda: len(events) >= 2, what="the events")
    finally:
        client.close()
        robot.close()
    decoded = [ros2.typestore().deserialize_cdr(e, ros2.TEACH_EVENT) for e in events]
    assert [e.event for e in decoded] == ["start", "stop"]  # the second demonstration's
    assert [taught.index for taught in robot.taught] == [1]
    status = robot.status_in_loop()
    assert (status["faults"], status["taught"], status["mode"]) == (1, 1, "idle")
