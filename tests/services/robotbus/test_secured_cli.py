"""``cprim sim robot``, ``cprim ingest`` and ``cprim execute`` as processes on the deployed
(TLS) router, taking their credentials as flags, ``CPRIM_ZENOH_*`` variables and a password
file, as docker-compose.yml and the README give them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

from helpers import STARTUP_TIMEOUT_S, wait_until
from mcap.reader import make_reader

from cprim.schemas import PrimitiveRecord
from cprim.services.executor.zenoh_backend import HOLD_REPEATS, ZenohRobot
from cprim.services.robotbus.messages import decode_wrench

CPRIM = str(Path(sys.executable).parent / "cprim")
ROBOT = "robot_a1"
DOWN_RECORD = PrimitiveRecord(
    frame_id="base", direction=(0.0, 0.0, -1.0), compliant_axes=[(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
)


def environment(tmp_path: Path, **zenoh: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("CPRIM_")}
    env.update({"HOME": str(tmp_path / "home"), "CPRIM_CACHE_DIR": str(tmp_path / "cache")})
    env.update({f"CPRIM_ZENOH_{name.upper()}": value for name, value in zenoh.items()})
    return env


def start(tmp_path: Path, name: str, args: list[str], env: dict[str, str]) -> subprocess.Popen:
    log = (tmp_path / f"{name}.log").open("w")
    return subprocess.Popen([CPRIM, *args], stdout=log, stderr=subprocess.STDOUT, env=env)


def wait_for_line(tmp_path: Path, name: str, process: subprocess.Popen, text: str) -> str:
    log = tmp_path / f"{name}.log"

    def logged() -> bool:
        assert process.poll() is None, log.read_text()
        return text in log.read_text()

    wait_until(logged, STARTUP_TIMEOUT_S, f"{name} to log {text!r}")
    return log.read_text()


def stop(process: subprocess.Popen) -> int:
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
    return process.wait(60)


def test_the_commands_take_their_credentials_and_work_on_the_secured_router(
    deployed_router, fleet_secrets, tmp_path
):
    connect = ["--mode", "client", "--connect", deployed_router.endpoint]
    ca = str(fleet_secrets.tls / "ca.pem")
    keys = [f"--key=*/{ROBOT}/ft_sensor/wrench/**", f"--key=*/{ROBOT}/tcp_pose/**"]
    ingest = start(
        tmp_path,
        "ingest",
        ["ingest", "--data-dir", str(tmp_path / "data"), *connect, *keys],
        environment(  # the variables, as docker-compose.yml gives them
            tmp_path,
            user="ingest",
            password_file=str(fleet_secrets.folder / "ingest.password"),
            tls_root_ca=ca,
        ),
    )
    flags = ["--scene", "funnel", "--robot", ROBOT, "--real-time-factor", "2", *connect]
    flags += ["--zenoh-user", "robot", "--zenoh-tls-root-ca", ca]
    flags += ["--zenoh-password-file", str(fleet_secrets.folder / "robot.password")]
    robot = start(
        tmp_path,
        "robot",
        ["sim", "robot", *flags],
        environment(tmp_path),
    )
    try:
        wait_for_line(tmp_path, "ingest", ingest, "recording")
        ready = wait_for_line(tmp_path, "robot", robot, "cprim sim robot:")
        assert "(user robot, TLS)" in ready
        record = tmp_path / "down.json"
        record.write_text(DOWN_RECORD.model_dump_json())
        execute = [CPRIM, "execute", "--record", str(record), "--robot", ROBOT, *connect]
        execute += ["--starts", "1", "--stale-ms", "1000", "--json", "--zenoh-tls-root-ca", ca]
        password = fleet_secrets.passwords["executor"]
        # A robot's identity cannot run the executor: it gets no robot's state (nor could it
        # reset or command one).
        as_robot = subprocess.run(
            execute,
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
            env=environment(tmp_path, user="robot", password=fleet_secrets.passwords["robot"]),
        )
        assert as_robot.returncode == 2, as_robot.stdout + as_robot.stderr
        assert f"no state from robot {ROBOT} on {deployed_router.endpoint}" in as_robot.stderr
        wrong = subprocess.run(
            execute,
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
            env=environment(tmp_path, user="executor", password="not-it"),  # noqa: S106
        )
        assert wrong.returncode == 2
        (line,) = [row for row in wrong.stderr.splitlines() if row.strip()]
        assert line.startswith("cprim: error: zenoh session on ")
        assert "presenting user executor, TLS" in line
        assert "not-it" not in line
        ran = subprocess.run(
            execute,
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
            env=environment(tmp_path, user="executor", password=password),
        )
        assert ran.returncode == 0, ran.stderr
        (run,) = [json.loads(row) for row in ran.stdout.splitlines()]
        assert run["robot"] == ROBOT
        # The robot followed the executor's commands (at least the HOLDs that end a run).
        link = ZenohRobot.connect(
            ROBOT,
            connect=[deployed_router.endpoint],
            mode="client",
            security=fleet_secrets.security("executor", tls=True),
        )
        with link:
            status = link.status()
        assert status is not None
        assert status["commands"] >= HOLD_REPEATS
        for output in (ran, as_robot, wrong):
            assert password not in output.stdout + output.stderr
    finally:
        assert stop(robot) == 0, (tmp_path / "robot.log").read_text()
        assert stop(ingest) == 0, (tmp_path / "ingest.log").read_text()
    frames = set()
    for path in (tmp_path / "data" / ROBOT).glob("*.mcap"):
        with path.open("rb") as stream:
            for _schema, channel, message in make_reader(stream).iter_messages():
                if "/ft_sensor/wrench" in channel.topic:
                    frames.add(decode_wrench(message.data).frame_id)
    assert frames == {"base"}
    for name in ("ingest", "robot"):
        text = (tmp_path / f"{name}.log").read_text()
        assert all(p not in text for p in fleet_secrets.passwords.values())
