"""Per-robot identities on the router ``provision --robot`` configures, with real sessions.

robot_7's credential publishes robot_7's state and receives robot_7's commands, and nothing
of robot_8's; it commands no robot. The default executor commands both robots, the cell's
executor ``cell_7`` only robot_7. "Did not arrive" is decided on observable order, as in
test_secured_router: the forger follows its forgery with a marker it may send; once the
router's witness has routed the marker, the forgery was dropped or is queued ahead of the
legitimate message sent next on the same links, so when that one has arrived the forgery
would have too.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import zenoh
from helpers import wait_until
from mcap.reader import make_reader

from cprim.pipeline.logs import ros2
from cprim.schemas import PrimitiveRecord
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
from cprim.services.robotbus.session import RmwPublisher, open_session

R7, R8 = "robot_7", "robot_8"
CPRIM = str(Path(sys.executable).parent / "cprim")
DOWN_RECORD = PrimitiveRecord(
    frame_id="base", direction=(0.0, 0.0, -1.0), compliant_axes=[(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
)


def command(execution_id: str) -> bytes:
    """A valid HOLD command, marked by its execution id."""
    return serialize_command(
        ImpedanceCommand(
            1, "base", CommandMode.HOLD, (0.0, 0.0, 0.05), (0.0,) * 9, (0.0,) * 9, execution_id
        )
    )


def wrench(frame_id: str) -> bytes:
    """A valid ``WrenchStamped``, marked by its frame id."""
    return ros2.serialize_wrench_stamped(time.time_ns(), frame_id, np.zeros(3), np.zeros(3))


def client(router, secrets, user: str) -> zenoh.Session:
    return open_session("client", [], [router.endpoint], secrets.security(user, tls=False))


def publisher(session: zenoh.Session, robot: str, topic: str) -> RmwPublisher:
    return RmwPublisher(session, keys.publish_key(robot, topic), os.urandom(16))


def commands_to(session: zenoh.Session, robot: str) -> list[str]:
    """The execution ids of the commands ``session`` receives on ``robot``'s command key."""
    received: list[str] = []
    session.declare_subscriber(
        keys.subscribe_key(robot, keys.COMMAND),
        lambda sample: received.append(deserialize_command(sample.payload.to_bytes()).execution_id),
    )
    return received


def _frames(data_dir, robot: str) -> list[str]:
    frames = []
    for path in sorted(data_dir.glob(f"{robot}/*.mcap")):
        with path.open("rb") as stream:
            for _schema, _channel, message in make_reader(stream).iter_messages():
                frames.append(decode_wrench(message.data).frame_id)
    return frames


def test_a_robots_credential_publishes_only_its_own_state(robot_router, robot_secrets, tmp_path):
    robot_router.witness(f"*/{R7}/ft_sensor/wrench/**")
    settings = load_settings(
        data_dir=tmp_path / "data",
        mode="client",
        listen=[],
        connect=[robot_router.endpoint],
        keys=["*/robot_$*/ft_sensor/wrench/**"],  # as compose partitions
        zenoh_user="ingest",
        zenoh_password_file=robot_secrets.folder / "ingest.password",
    )
    ingest = Ingest(settings)
    ingest.start()
    r7 = client(robot_router, robot_secrets, R7)
    r8 = client(robot_router, robot_secrets, R8)
    try:
        forged = publisher(r7, R8, keys.WRENCH)
        own = publisher(r7, R7, keys.WRENCH)
        wait_until(lambda: forged.matched, what="robot_7 to see the ingest's subscriber")
        wait_until(lambda: own.matched, what="robot_7 to see the witness")
        for _ in range(5):
            forged.put(wrench("forged"))
        own.put(wrench("robot_7"))  # the marker, and robot_7's own state
        wait_until(lambda: robot_router.seen, what="the router to route robot_7's marker")
        state = publisher(r8, R8, keys.WRENCH)
        wait_until(lambda: state.matched, what="robot_8 to see the ingest's subscriber")
        state.put(wrench("robot_8"))
        wait_until(lambda: ingest.stats().total >= 2, what="the ingest to record both robots")
    finally:
        for session in (r7, r8):
            session.close()
        ingest.stop()
    assert _frames(tmp_path / "data", R8) == ["robot_8"]
    assert _frames(tmp_path / "data", R7) == ["robot_7"]


def test_a_robots_credential_commands_no_robot_and_hears_only_its_own(robot_router, robot_secrets):
    robot_router.witness("*/*/ft_sensor/wrench/**")
    r7 = client(robot_router, robot_secrets, R7)
    listener = client(robot_router, robot_secrets, R7)  # robot_7's credential, listening
    r8 = client(robot_router, robot_secrets, R8)
    executor = client(robot_router, robot_secrets, "executor")
    try:
        at_r8 = commands_to(r8, R8)
        overheard = commands_to(listener, R8)
        at_r7 = commands_to(listener, R7)
        forged = publisher(r7, R8, keys.COMMAND)
        marker = publisher(r7, R7, keys.WRENCH)
        wait_until(lambda: forged.matched, what="robot_7 to see robot_8's subscriber")
        wait_until(lambda: marker.matched, what="robot_7 to see the witness")
        for _ in range(5):
            forged.put(command("forged"))
        marker.put(wrench("marker"))
        wait_until(lambda: robot_router.seen, what="the router to route robot_7's marker")
        to_r8 = publisher(executor, R8, keys.COMMAND)
        to_r7 = publisher(executor, R7, keys.COMMAND)
        wait_until(lambda: to_r8.matched and to_r7.matched, what="the executor to see both")
        to_r8.put(command("executor-to-8"))
        to_r7.put(command("executor-to-7"))  # after robot_8's, on the same links
        wait_until(lambda: at_r8 and at_r7, what="the executor's commands at both robots")
        assert at_r8 == ["executor-to-8"]
        assert at_r7 == ["executor-to-7"]
        assert overheard == []
    finally:
        for session in (r7, listener, r8, executor):
            session.close()


def test_an_executor_commands_only_the_robots_it_is_provisioned_for(robot_router, robot_secrets):
    robot_router.witness(f"*/{R7}/impedance/command/**")
    r7 = client(robot_router, robot_secrets, R7)
    r8 = client(robot_router, robot_secrets, R8)
    cell = client(robot_router, robot_secrets, "cell_7")
    executor = client(robot_router, robot_secrets, "executor")
    try:
        at_r8 = commands_to(r8, R8)
        at_r7 = commands_to(r7, R7)
        forged = publisher(cell, R8, keys.COMMAND)
        own = publisher(cell, R7, keys.COMMAND)
        wait_until(lambda: forged.matched, what="cell_7 to see robot_8's subscriber")
        wait_until(lambda: own.matched, what="cell_7 to see robot_7's subscriber")
        for _ in range(5):
            forged.put(command("cell-to-8"))
        own.put(command("cell-to-7"))  # the marker, and the cell's own robot's command
        wait_until(lambda: robot_router.seen, what="the router to route the cell's marker")
        legitimate = publisher(executor, R8, keys.COMMAND)
        wait_until(lambda: legitimate.matched, what="the executor to see robot_8's subscriber")
        legitimate.put(command("executor-to-8"))
        wait_until(lambda: at_r8 and at_r7, what="the commands at both robots")
        assert at_r8 == ["executor-to-8"]
        assert at_r7 == ["cell-to-7"]
    finally:
        for session in (r7, r8, cell, executor):
            session.close()


def test_the_commands_run_on_their_own_identities(robot_router, robot_secrets, tmp_path):
    """``cprim sim robot`` as robot_7 and ``cprim execute`` as the cell's executor work; the
    executor run with robot_8's credential gets no state of robot_7."""
    connect = ["--mode", "client", "--connect", robot_router.endpoint]
    env = {k: v for k, v in os.environ.items() if not k.startswith("CPRIM_")}
    env.update({"HOME": str(tmp_path / "home"), "CPRIM_CACHE_DIR": str(tmp_path / "cache")})
    flags = ["--scene", "funnel", "--robot", R7, "--real-time-factor", "2", *connect]
    flags += [
        "--zenoh-user",
        R7,
        "--zenoh-password-file",
        str(robot_secrets.folder / f"{R7}.password"),
    ]
    log = tmp_path / "robot.log"
    with log.open("w") as out:
        robot = subprocess.Popen(
            [CPRIM, "sim", "robot", *flags], stdout=out, stderr=subprocess.STDOUT, env=env
        )
    try:
        wait_until(
            lambda: "cprim sim robot:" in log.read_text() or robot.poll() is not None,
            what="the robot",
        )
        assert robot.poll() is None, log.read_text()
        record = tmp_path / "down.json"
        record.write_text(DOWN_RECORD.model_dump_json())
        execute = [CPRIM, "execute", "--record", str(record), "--robot", R7, *connect]
        execute += ["--starts", "1", "--stale-ms", "1000", "--json"]

        def run_as(user: str) -> subprocess.CompletedProcess[str]:
            password = robot_secrets.folder / f"{user}.password"
            as_user = {**env, "CPRIM_ZENOH_USER": user, "CPRIM_ZENOH_PASSWORD_FILE": str(password)}
            return subprocess.run(
                execute, capture_output=True, text=True, timeout=120, check=False, env=as_user
            )

        other = run_as(R8)
        assert other.returncode == 2, other.stdout + other.stderr
        assert f"no state from robot {R7} on {robot_router.endpoint}" in other.stderr
        ran = run_as("cell_7")
        assert ran.returncode == 0, ran.stderr
        (run,) = [json.loads(row) for row in ran.stdout.splitlines()]
        assert run["robot"] == R7
    finally:
        robot.send_signal(signal.SIGTERM)
        assert robot.wait(60) == 0, log.read_text()
