"""The fleet shape of docker-compose.yml, on loopback: everyone a client of one Zenoh router.

A Zenoh session in router mode (the router zenohd runs) on a free port; two ingests in
client mode partitioned by key expression (``robot_a…`` and ``robot_b…``), cataloguing into
one PostgreSQL database with the API and its worker; a teaching robot ``robot_a1`` and an
executing robot ``robot_b1``, both clients; ``cprim execute`` a client too. Every part is
the real one, as processes, except the router, which is this test's own Zenoh session.
"""

import json
import secrets
import subprocess
import sys
from pathlib import Path

import pytest
import zenoh
from harness.launch import ChildProcess, ServerProcess, free_port
from helpers import STARTUP_TIMEOUT_S, wait_until

from cprim.schemas.api import SegmentView
from cprim.services.client import Client

CPRIM = str(Path(sys.executable).parent / "cprim")


@pytest.fixture
def router():
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = zenoh.Config()
    config.insert_json5("mode", '"router"')
    config.insert_json5("listen/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    yield endpoint
    session.close()


def wait_for(child: ChildProcess, text: str) -> None:
    """Until ``child`` has logged ``text``; fails at once if it exits first."""

    def logged() -> bool:
        assert child.process is not None
        assert child.process.poll() is None, child.output()
        return text in child.output()

    wait_until(logged, STARTUP_TIMEOUT_S, f"{child.args[0]} to log {text!r}")


def test_teach_learn_and_execute_through_a_router(tmp_path, router, postgres_url):
    token = secrets.token_urlsafe(16)
    env = {"CPRIM_ADMIN_TOKEN": token, "CPRIM_DATABASE_URL": postgres_url}
    children: list[ChildProcess] = []

    def spawn(name: str, args: list[str]) -> ChildProcess:
        child = ChildProcess(args, tmp_path / f"{name}.log", env)
        child.spawn()
        children.append(child)
        return child

    api = ServerProcess(tmp_path / "api", env=env)
    try:
        # The children start side by side; each is waited for before it is needed.
        ingests = []
        for part in ("a", "b"):
            keys = [
                f"--key=*/robot_{part}$*/{topic}/**"
                for topic in ("ft_sensor/wrench", "tcp_pose", "teach/events")
            ]
            ingest = spawn(
                f"ingest-{part}",
                [
                    "ingest",
                    "--data-dir",
                    str(tmp_path / f"ingest-{part}"),
                    "--mode",
                    "client",
                    "--connect",
                    router,
                    "--rotate-on-teach-stop",
                    *keys,
                ],
            )
            ingests.append(ingest)
        api.start(timeout_s=STARTUP_TIMEOUT_S)
        for ingest in ingests:
            wait_for(ingest, "recording")
        client = ["--mode", "client", "--connect", router]
        teacher = spawn(
            "robot_a1",
            [
                "sim",
                "robot",
                "--scene",
                "funnel",
                "--robot",
                "robot_a1",
                *client,
                "--teach",
                "2",
                "--label",
                "funnel",
                "--exit-after-teach",
                "--teacher",
                "precise",
                "--real-time-factor",
                "2",
            ],
        )
        executor_robot = spawn(
            "robot_b1",
            ["sim", "robot", "--scene", "funnel-shifted", "--robot", "robot_b1", *client],
        )
        assert teacher.process is not None
        assert teacher.process.wait(STARTUP_TIMEOUT_S) == 0, teacher.output()
        assert "cprim sim robot:" in teacher.output()
        wait_for(executor_robot, "cprim sim robot:")

        api_client = Client(api.url, token, timeout_s=60.0)

        def funnel_segments() -> list[SegmentView]:
            found = [
                segment
                for log in api_client.logs.list(robot="robot_a1", status="closed").logs
                for segment in api_client.logs.segments(log.id).segments
                if segment.label == "funnel"
            ]
            return found if len(found) >= 2 else []

        segments = wait_until(funnel_segments, what="two closed funnel demonstrations")
        assert len(segments) == 2
        learned = api_client.primitives.learn("funnel", segments, wait_s=60.0)
        assert learned.number == 1
        assert len(learned.record.compliant_axes) == 2

        execute = subprocess.run(
            [
                CPRIM,
                "execute",
                "funnel@latest",
                "--api",
                api.url,
                "--token",
                token,
                "--robot",
                "robot_b1",
                *client,
                "--starts",
                "2",
                "--seed",
                "3",
                "--cache-dir",
                str(tmp_path / "cache"),
                "--json",
            ],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert execute.returncode == 0, execute.stderr
        runs = [json.loads(line) for line in execute.stdout.splitlines()]
        assert [run["stop_reason"] for run in runs] == ["stall", "stall"]
        assert all(run["success"] for run in runs), runs
        reports = api_client.executions.list("funnel", 1).executions
        assert sorted(r.robot for r in reports) == ["robot_b1", "robot_b1"]
        api_client.close()
    finally:
        codes = [child.stop() for child in reversed(children)]
        api.stop()
    assert codes == [0] * len(children), [child.output()[-500:] for child in children]
    # Each ingest recorded its half of the fleet only.
    for part, robot in (("a", "robot_a1"), ("b", "robot_b1")):
        recorded = sorted(p.name for p in (tmp_path / f"ingest-{part}").iterdir() if p.is_dir())
        assert recorded == [robot]
    assert len(list((tmp_path / "ingest-a" / "robot_a1").glob("*.mcap"))) == 2
