"""``cprim sim robot``: the MuJoCo cell as a robot on Zenoh, with real sessions on loopback.

The robot runs in-process (:class:`SimRobot` on a thread of its own) for most tests, with a
client peer connected to its explicit endpoint (a free port, multicast off); one test runs
the real command as a child process and stops it with SIGTERM.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
import zenoh
from harness.launch import ChildProcess, free_port
from helpers import STARTUP_TIMEOUT_S, wait_until
from typer.testing import CliRunner

from cprim.pipeline.logs import ros2
from cprim.services.cli import app
from cprim.services.robotbus import keys
from cprim.services.robotbus.attachment import decode as decode_attachment
from cprim.services.robotbus.messages import CommandMode, ImpedanceCommand, serialize_command
from cprim.services.robotbus.session import open_session
from cprim.services.sim.params import RobotParams, SensorParams, TeacherParams
from cprim.services.sim.robot import SimRobot
from cprim.services.sim.robot_bus import publisher_gid
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.session import record_demonstrations
from cprim.services.sim.teacher import DemonstrationEnd

ROBOT = "sim_robot"
QUIET = SensorParams(force_noise_n=0.0, position_noise_m=0.0)


def endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


@contextmanager
def running_robot(scene: str = "funnel", **params) -> Iterator[tuple[SimRobot, zenoh.Session]]:
    """A started robot on a free port and a client peer connected to it."""
    sensor = params.pop("sensor", None)
    listen = endpoint()
    robot = SimRobot(ROBOT, scene, params=RobotParams(**params), sensor=sensor, listen=[listen])
    robot.open()
    robot.start()
    client = open_session("peer", [], [listen])
    try:
        status(client)  # the robot answers: the routes are up
        yield robot, client
    finally:
        client.close()
        robot.close()
    assert robot.error is None


def query(client: zenoh.Session, key: str, payload: bytes | None = None):
    """(ok body, error body) of the first reply, retried until the queryable is reachable."""
    reply = wait_until(
        lambda: next(iter(client.get(key, payload=payload, timeout=2.0)), None),
        what=f"a reply on {key}",
    )
    if reply.ok is not None:
        return json.loads(reply.ok.payload.to_bytes()), None
    text = reply.err.payload.to_bytes().decode()
    assert "\n" not in text
    return None, json.loads(text)


def status(client: zenoh.Session) -> dict:
    body, error = query(client, keys.status_key(ROBOT))
    assert error is None, error
    return body


def reset(client: zenoh.Session, body: dict | bytes | None):
    payload = body if isinstance(body, bytes | None) else json.dumps(body).encode()
    return query(client, keys.reset_key(ROBOT), payload)


def status_after(client: zenoh.Session, earlier: dict, robot_s: float) -> dict:
    """The first status at least ``robot_s`` of robot time after the status ``earlier``."""
    since_ns = earlier["stamp_ns"] + round(robot_s * 1e9)
    return wait_until(
        lambda: (s := status(client))["stamp_ns"] >= since_ns and s,
        what=f"{robot_s} s of robot time",
    )


def command_publisher(client: zenoh.Session) -> zenoh.Publisher:
    publisher = client.declare_publisher(keys.publish_key(ROBOT, keys.COMMAND))
    wait_until(lambda: publisher.matching_status.matching, what="the robot's subscriber")
    return publisher


def impedance(setpoint, k: float, d: float, mode=CommandMode.IMPEDANCE, frame="base") -> bytes:
    return serialize_command(
        ImpedanceCommand(
            stamp_ns=time.time_ns(),
            frame_id=frame,
            mode=mode,
            setpoint_m=tuple(setpoint),
            stiffness_n_m=tuple((k * np.eye(3)).ravel()),
            damping_n_s_m=tuple((d * np.eye(3)).ravel()),
        )
    )


class Collector:
    """Every sample on a key expression: (key, payload, attachment, receive time in epoch ns)."""

    def __init__(self, client: zenoh.Session, key: str) -> None:
        self.samples: list[tuple[str, bytes, bytes | None, float]] = []
        self._lock = threading.Lock()
        self._subscriber = client.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        attachment = None if sample.attachment is None else sample.attachment.to_bytes()
        with self._lock:
            self.samples.append(
                (str(sample.key_expr), sample.payload.to_bytes(), attachment, time.time_ns())
            )

    def snapshot(self):
        with self._lock:
            return list(self.samples)

    def decoded(self, msgtype: str):
        return [ros2.typestore().deserialize_cdr(p, msgtype) for _k, p, _a, _t in self.snapshot()]


def stamp_ns(message) -> int:
    return int(message.header.stamp.sec) * 10**9 + int(message.header.stamp.nanosec)


def latest_stamp_ns(collector: Collector, msgtype: str) -> int:
    messages = collector.decoded(msgtype)
    return stamp_ns(messages[-1]) if messages else 0


def test_state_arrives_at_the_sensor_rate_with_rmw_attachments():
    with running_robot("funnel") as (_robot, client):
        wrench = Collector(client, keys.subscribe_key(ROBOT, keys.WRENCH))
        pose = Collector(client, keys.subscribe_key(ROBOT, keys.POSE))
        wait_until(lambda: len(wrench.snapshot()) > 5, what="wrenches")
        # One second of the robot's own clock (status stamps are sample stamps), then the
        # samples it published in that second, counted by their stamps.
        begin = status(client)
        truth = status_after(client, begin, 1.0)
        for collector, msgtype in ((wrench, ros2.WRENCH_STAMPED), (pose, ros2.POSE_STAMPED)):
            wait_until(
                lambda c=collector, m=msgtype: latest_stamp_ns(c, m) >= truth["stamp_ns"],
                what="the samples up to the status",
            )
    wrench_stamps = [stamp_ns(m) for m in wrench.decoded(ros2.WRENCH_STAMPED)]
    second = [t for t in wrench_stamps if begin["stamp_ns"] <= t < begin["stamp_ns"] + 10**9]
    assert len(second) == 100  # 100 Hz on the robot's clock
    # Paced in real time: no sample is stamped later than one sample period (10 ms) after
    # the wall-clock moment it arrived (the robot clock never runs ahead of the wall).
    received_ns = [t for _k, _p, _a, t in wrench.snapshot()]
    assert all(
        arrived >= stamped - 10_000_000 - 1_000_000
        for arrived, stamped in zip(received_ns, wrench_stamps, strict=True)
    )

    for collector, topic, msgtype in (
        (wrench, keys.WRENCH, ros2.WRENCH_STAMPED),
        (pose, keys.POSE, ros2.POSE_STAMPED),
    ):
        samples = collector.snapshot()
        assert {key for key, *_ in samples} == {keys.publish_key(ROBOT, topic)}
        attachments = [decode_attachment(a) for _k, _p, a, _t in samples]
        assert all(a is not None and a.gid == publisher_gid(ROBOT, topic) for a in attachments)
        sequence = [a.sequence_number for a in attachments]
        assert sequence == list(range(sequence[0], sequence[0] + len(sequence)))
        messages = collector.decoded(msgtype)
        stamps = np.array([stamp_ns(m) for m in messages])
        assert np.all(np.diff(stamps) == 10_000_000)  # one sample period of the robot clock
        assert abs(stamps[-1] - time.time_ns()) < 600e9  # epoch-like (not from zero)
        assert {m.header.frame_id for m in messages} == {"base"}
    assert publisher_gid(ROBOT, keys.WRENCH) != publisher_gid(ROBOT, keys.POSE)
    last_wrench = wrench.decoded(ros2.WRENCH_STAMPED)[-1].wrench
    assert (last_wrench.torque.x, last_wrench.torque.y, last_wrench.torque.z) == (0.0, 0.0, 0.0)
    # At rest on the wall, no push: force is noise (0.1 N std) around zero.
    forces = np.array(
        [
            [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
            for m in wrench.decoded(ros2.WRENCH_STAMPED)
        ]
    )
    assert np.all(np.abs(forces.mean(axis=0)) < 0.05)
    assert 0.05 < forces.std() < 0.2
    last_pose = pose.decoded(ros2.POSE_STAMPED)[-1].pose
    position = np.array([last_pose.position.x, last_pose.position.y, last_pose.position.z])
    np.testing.assert_allclose(position, truth["position_m"], atol=5e-4)
    orientation = last_pose.orientation
    assert (orientation.x, orientation.y, orientation.z, orientation.w) == (0.0, 0.0, 0.0, 1.0)
    assert truth["mode"] == "idle"
    assert truth["robot"] == ROBOT
    assert truth["scene"] == "funnel"


def test_teaching_two_funnel_demonstrations_publishes_labelled_events():
    with running_robot(
        "funnel", teach=2, label="to-bottom", real_time_factor=10.0, teach_wait_s=60.0
    ) as (robot, client):
        # Waiting for a teach-event subscriber: teaching, so resets and commands are refused.
        before = status(client)
        assert before["mode"] == "teaching"
        assert before["taught"] == 0
        body, error = reset(client, {"start_m": [0.0, 0.0, 0.05]})
        assert body is None
        assert "teaching" in error["error"]
        publisher = command_publisher(client)
        publisher.put(impedance([0.0, 0.0, 0.0], 100.0, 10.0))
        wait_until(lambda: status(client)["rejected"].get("teaching") == 1, what="rejection")
        poses = Collector(client, keys.subscribe_key(ROBOT, keys.POSE))
        wait_until(lambda: len(poses.snapshot()) > 0, what="poses")
        events = Collector(client, keys.subscribe_key(ROBOT, keys.TEACH))  # teaching begins
        wait_until(lambda: len(events.snapshot()) >= 4, what="four events")
        wait_until(lambda: status(client)["mode"] == "idle", what="the end of teaching")
        after = status(client)

    decoded = events.decoded(ros2.TEACH_EVENT)
    assert [(e.event, e.label) for e in decoded] == [
        ("start", "to-bottom"),
        ("stop", "to-bottom"),
        ("start", "to-bottom"),
        ("stop", "to-bottom"),
    ]
    event_stamps = [stamp_ns(e) for e in decoded]
    assert event_stamps == sorted(event_stamps)
    assert len(set(event_stamps)) == 4
    assert [key for key, *_ in events.snapshot()] == [keys.publish_key(ROBOT, keys.TEACH)] * 4

    scene = build_scene("funnel")
    starts = scene.demonstration_starts_m(2)
    assert [t.end for t in robot.taught] == [DemonstrationEnd.GOAL] * 2
    by_stamp = {stamp_ns(m): m.pose.position for m in poses.decoded(ros2.POSE_STAMPED)}
    for taught, start, (begin, end) in zip(
        robot.taught, starts, [event_stamps[0:2], event_stamps[2:4]], strict=True
    ):
        assert (taught.start_stamp_ns, taught.stop_stamp_ns) == (begin, end)
        assert taught.distance_to_goal_m < TeacherParams().goal_radius_m
        assert 1.0 < taught.duration_s < 10.0
        # The sample stamped like the start event already shows the tool at the start.
        first = by_stamp[begin]
        np.testing.assert_allclose([first.x, first.y, first.z], start, atol=5e-4)
        last = by_stamp[end]
        assert scene.goal.distance_m([last.x, last.y, last.z]) < 0.004
    assert after["taught"] == 2
    assert after["distance_to_goal_m"] < 0.004
    assert after["rejected"] == {"teaching": 1}
    assert after["commands"] == 0


def test_impedance_command_moves_the_tool_and_hold_and_timeout_hold_it_still():
    with running_robot("free", sensor=QUIET) as (_robot, client):
        body, error = reset(client, {"start_m": [0.0, 0.0, 0.0]})
        assert error is None
        assert body["position_m"] == [0.0, 0.0, 0.0]
        publisher = command_publisher(client)
        k, mass = 20.0, 0.5
        payloads = {
            "impedance": impedance([0.0, 0.0, -0.05], k, 2.0 * np.sqrt(k * mass)),
            "hold": impedance([0.0, 0.0, -0.05], k, 2.0, mode=CommandMode.HOLD),
        }
        sending = {"what": "impedance"}
        stop = threading.Event()

        def send() -> None:
            while not stop.wait(0.01):
                if sending["what"] in payloads:
                    publisher.put(payloads[sending["what"]])

        sender = threading.Thread(target=send)
        sender.start()
        try:
            moving = wait_until(
                lambda: (s := status(client))["position_m"][2] < -0.01 and s, what="motion"
            )
            assert moving["mode"] == "impedance"
            assert moving["force_command_n"][2] != 0.0
            np.testing.assert_allclose(moving["position_m"][:2], 0.0, atol=1e-9)
            sending["what"] = "hold"
            wait_until(lambda: status(client)["mode"] == "hold", what="hold")
            held = [status(client)]
            held.append(status_after(client, held[-1], 0.3))
            held.append(status_after(client, held[-1], 0.2))
            sending["what"] = "impedance"
            wait_until(lambda: status(client)["mode"] == "impedance", what="impedance again")
            sending["what"] = "nothing"  # the executor goes silent
            timed_out = wait_until(
                lambda: (s := status(client))["timeouts"] >= 1 and s["mode"] == "hold" and s,
                what="the timeout",
            )
            settled = status_after(client, timed_out, 0.3)
            later = status_after(client, settled, 0.2)
        finally:
            stop.set()
            sender.join()
        assert reset(client, {"start_m": [0.0, 0.0, 0.0]})[1] is None
        cleared = status(client)

    # HOLD: the robot brakes the moving tool and holds it still (a protective stop), near
    # where the hold began (critically damped at 500 N/m: within a few mm).
    assert abs(held[0]["velocity_m_s"][2]) > 1e-3
    for sample in held[1:]:
        assert sample["mode"] == "hold"
        assert np.linalg.norm(sample["velocity_m_s"]) < 1e-3
    np.testing.assert_allclose(held[2]["position_m"], held[1]["position_m"], atol=1e-5)
    assert abs(held[1]["position_m"][2] - held[0]["position_m"][2]) < 0.005
    # Timeout: the robot stopped following by itself, and holds the tool still too.
    assert timed_out["timeouts"] >= 1
    assert np.linalg.norm(later["velocity_m_s"]) < 1e-3
    np.testing.assert_allclose(later["position_m"], settled["position_m"], atol=1e-5)
    assert abs(later["position_m"][2] - timed_out["position_m"][2]) < 0.005
    assert later["commands"] > 20
    assert later["rejected"] == {}
    # The age of each IMPEDANCE command taken up (all stamped when the payload was built, so
    # they age as the test runs); a reset forgets them.
    ages = later["command_age_ms"]
    assert 0 < ages["count"] <= later["commands"]
    assert ages["p50"] <= ages["p90"] <= ages["p99"] <= ages["max"]
    assert cleared["command_age_ms"] == {
        "count": 0,
        "p50": None,
        "p90": None,
        "p99": None,
        "max": None,
    }


def test_reset_to_a_start_a_random_start_and_another_scene():
    funnel, shifted = build_scene("funnel"), build_scene("funnel-shifted")
    with running_robot("funnel", real_time_factor=5.0, sensor=QUIET) as (_robot, client):
        poses = Collector(client, keys.subscribe_key(ROBOT, keys.POSE))
        wait_until(lambda: len(poses.snapshot()) > 0, what="poses")
        start = funnel.demonstration_starts_m(3)[2]
        before = status(client)
        body, error = reset(client, {"start_m": start.tolist()})
        assert error is None
        assert body["scene"] == "funnel"
        np.testing.assert_allclose(body["position_m"], start, atol=1e-12)
        assert body["stamp_ns"] > before["stamp_ns"]
        wait_until(
            lambda: any(stamp_ns(m) == body["stamp_ns"] for m in poses.decoded(ros2.POSE_STAMPED)),
            what="the sample of the reset",
        )
        sample = next(
            m for m in poses.decoded(ros2.POSE_STAMPED) if stamp_ns(m) == body["stamp_ns"]
        ).pose.position
        np.testing.assert_allclose([sample.x, sample.y, sample.z], start, atol=1e-12)
        resting = status(client)
        np.testing.assert_allclose(resting["position_m"], start, atol=1e-6)  # at rest, no force

        body, error = reset(client, {"random": {"count": 5, "seed": 3, "index": 4}})
        expected = funnel.random_starts_m(5, np.random.default_rng(3))[4]
        assert error is None
        np.testing.assert_allclose(body["position_m"], expected, atol=1e-12)

        body, error = reset(
            client, {"scene": "funnel-shifted", "random": {"count": 4, "seed": 9, "index": 1}}
        )
        expected = shifted.random_starts_m(4, np.random.default_rng(9))[1]
        assert error is None
        assert body["scene"] == "funnel-shifted"
        np.testing.assert_allclose(body["position_m"], expected, atol=1e-12)
        swapped = status(client)
        assert swapped["scene"] == "funnel-shifted"
        assert swapped["mode"] == "idle"
        assert swapped["distance_to_goal_m"] == pytest.approx(
            shifted.goal.distance_m(swapped["position_m"]), abs=1e-9
        )
        assert swapped["distance_to_goal_m"] != pytest.approx(
            funnel.goal.distance_m(swapped["position_m"]), abs=1e-3
        )


BAD_RESETS = [
    (None, "payload"),
    (b"not json", "payload"),
    (b"[1, 2, 3]", "payload"),
    ({"start_m": [0.0, 0.0]}, "start_m"),
    ({"start_m": [0.0, "a", 0.0]}, "start_m"),
    ({"start_m": [0.05, 0.0, 0.2]}, "start_m"),  # floating above the funnel
    ({"random": {"count": 3, "seed": 0, "index": 3}}, "random.index"),
    ({"random": {"count": 0, "seed": 0, "index": 0}}, "random.count"),
    ({"random": {"count": 3, "index": 0}}, "random.seed"),
    (
        {"random": {"count": 3, "seed": 0, "index": 0}, "scene": "bowl"},
        "scene: unknown scene 'bowl'",
    ),
    ({"scene": "funnel-shifted"}, "start_m"),
    ({"start_m": [0.0, 0.0, 0.1], "random": {"count": 1, "seed": 0, "index": 0}}, "start_m"),
    ({"start": [0.0, 0.0, 0.1]}, "start"),
]


def test_bad_reset_payloads_get_an_error_naming_the_field():
    with running_robot("funnel", real_time_factor=5.0) as (_robot, client):
        before = status(client)
        for payload, expected in BAD_RESETS:
            field = expected.split(":")[0]
            body = payload if isinstance(payload, bytes | None) else json.dumps(payload).encode()
            ok, error = reset(client, body)
            assert ok is None, (payload, ok)
            assert error["field"] == field, (payload, error)
            assert error["error"].startswith(expected), (payload, error)
        after = status(client)
    assert after["scene"] == "funnel"
    assert after["mode"] == "idle"
    np.testing.assert_allclose(after["position_m"], before["position_m"], atol=1e-6)


def test_bad_commands_are_counted_and_the_robot_keeps_publishing():
    with running_robot("free", real_time_factor=2.0) as (_robot, client):
        wrench = Collector(client, keys.subscribe_key(ROBOT, keys.WRENCH))
        publisher = command_publisher(client)
        publisher.put(b"\x00\x01\x00\x00garbage")
        publisher.put(impedance([0.0, 0.0, 0.0], 100.0, 10.0, frame="world"))
        publisher.put(impedance([0.0, 0.0, 0.0], 1e7, 10.0))  # beyond a 1 kHz controller
        wait_until(lambda: sum(status(client)["rejected"].values()) == 3, what="rejections")
        count = len(wrench.snapshot())
        wait_until(lambda: len(wrench.snapshot()) > count + 20, what="more wrenches")
        after = status(client)
    assert after["rejected"] == {"bad_payload": 1, "wrong_frame": 1, "unstable_gains": 1}
    assert after["commands"] == 0
    assert after["mode"] == "idle"
    assert after["force_command_n"] == [0.0, 0.0, 0.0]


def test_the_command_runs_teaches_and_exits_cleanly_on_sigterm(tmp_path):
    listen = endpoint()
    child = ChildProcess(
        [
            "sim",
            "robot",
            "--scene",
            "funnel",
            "--listen",
            listen,
            "--connect",
            endpoint(),
            "--teach",
            "1",
            "--teacher",
            "precise",
            "--teach-wait-s",
            "0",
            "--real-time-factor",
            "20",
        ],
        tmp_path / "robot.log",
    )
    child.spawn()
    try:
        wait_until(lambda: "listening on" in child.output(), STARTUP_TIMEOUT_S, "ready")
        ready = child.output().splitlines()[0]
        assert ready.startswith(f"cprim sim robot: {ROBOT} on scene funnel, listening on {listen}")
        wait_until(lambda: "demonstration 1/1" in child.output(), what="taught")
        client = open_session("peer", [], [listen])
        try:
            assert status(client)["taught"] == 1
        finally:
            client.close()
    finally:
        code = child.stop()
    assert code == 0, child.output()
    output = child.output()
    assert "demonstration 1/1 (funnel): goal after" in output
    assert output.rstrip().endswith(f"cprim sim robot: {ROBOT} stopped")
    assert "Traceback" not in output


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--scene", "bowl"], "unknown scene 'bowl'"),
        (["--scene", "funnel", "--listen", "7448"], "invalid listen endpoint '7448'"),
        (["--scene", "funnel", "--robot", "a/b"], "invalid robot name 'a/b'"),
        (["--scene", "funnel", "--real-time-factor", "0"], "real_time_factor=0.0"),
        (["--scene", "funnel", "--command-timeout-ms", "-5"], "command_timeout_ms=-5.0"),
        (["--scene", "funnel", "--mu", "-1"], "cell parameter mu=-1.0"),
        (["--scene", "funnel", "--rate-hz", "300"], "rate_hz=300"),
        (["--scene", "funnel", "--exit-after-teach"], "--exit-after-teach needs --teach"),
        (["--scene", "funnel", "--mode", "router"], "invalid mode 'router'"),
    ],
)
def test_bad_input_ends_with_one_line(args, needle):
    result = CliRunner().invoke(app, ["sim", "robot", "--connect", endpoint(), *args])
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("cprim: error: ")
    assert needle in lines[0]


def test_a_port_in_use_ends_with_one_line():
    listen = endpoint()
    holder = SimRobot(ROBOT, "free", listen=[listen])
    holder.open()
    try:
        result = CliRunner().invoke(
            app, ["sim", "robot", "--scene", "free", "--listen", listen, "--connect", endpoint()]
        )
    finally:
        holder.close()
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("cprim: error: zenoh session on ")
    assert "Address already in use" in lines[0]


def test_taught_demonstrations_move_as_a_recorded_session_with_the_same_seed(tmp_path):
    written = record_demonstrations("funnel", tmp_path, count=2, seed=3)
    params = RobotParams(
        teach=2, seed=3, real_time_factor=100.0, teach_wait_s=0.0, exit_after_teach=True
    )
    robot = SimRobot(ROBOT, "funnel", params=params, listen=[endpoint()])
    robot.open()
    try:
        robot.run()  # returns by itself after the last demonstration
    finally:
        robot.close()
    assert [t.end for t in robot.taught] == [item.run.end for item in written]
    for taught, item in zip(robot.taught, written, strict=True):
        np.testing.assert_array_equal(taught.start_m, item.run.start_m)
        np.testing.assert_array_equal(taught.end_m, item.run.end_m)  # the same physics
        assert taught.duration_s == pytest.approx(item.run.duration_s, abs=1e-9)
