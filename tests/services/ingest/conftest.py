"""Helpers of the ingest tests: free ports, the publisher process, `cprim ingest`, readers."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import zenoh
from harness.launch import free_port
from helpers import STARTUP_TIMEOUT_S, wait_until
from mcap.reader import make_reader

HERE = Path(__file__).resolve().parent
CPRIM = str(Path(sys.executable).parent / "cprim")
PYMCAP = str(Path(sys.executable).parent / "pymcap-cli")


@pytest.fixture
def endpoint():
    return f"tcp/127.0.0.1:{free_port()}"


class Publisher:
    """tests/services/ingest/rmw_publisher.py running: it stays connected until :meth:`finish`."""

    def __init__(self, spec: dict, tmp_path: Path):
        spec_path = tmp_path / f"spec-{time.monotonic_ns()}.json"
        spec_path.write_text(json.dumps(spec))
        self.process = subprocess.Popen(
            [sys.executable, str(HERE / "rmw_publisher.py"), str(spec_path)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    def wait_published(self) -> None:
        """Until it has published everything (it prints ``published``; a failure exits)."""
        assert self.process.stdout is not None
        line = self.process.stdout.readline()  # a line, or "" when it exits
        if line.strip() != "published":
            _out, err = self.process.communicate(timeout=STARTUP_TIMEOUT_S)
            raise AssertionError(f"the publisher exited {self.process.returncode}: {err}")

    def finish(self) -> None:
        """Let it close its session and exit; it must exit 0."""
        _out, err = self.process.communicate(timeout=STARTUP_TIMEOUT_S)
        assert self.process.returncode == 0, err


def run_publisher(spec: dict, tmp_path: Path, *, wait: bool = True) -> Publisher:
    """Start the publisher with ``spec``; unless told, return once it has published all."""
    publisher = Publisher(spec, tmp_path)
    if wait:
        publisher.wait_published()
    return publisher


def published(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


class IngestProcess:
    """`cprim ingest` as a real process; stderr goes to a file that the test can read.

    Its status line (messages recorded per robot) is logged every 0.1 s, for
    :meth:`wait_recorded`.
    """

    def __init__(self, tmp_path: Path, *args: str, env: dict | None = None):
        self.log = tmp_path / f"ingest-{time.monotonic_ns()}.log"
        self._stderr = self.log.open("w")
        self.process = subprocess.Popen(
            [CPRIM, "ingest", *args],
            stdout=subprocess.DEVNULL,
            stderr=self._stderr,
            env={**os.environ, "CPRIM_STATUS_INTERVAL_S": "0.1", **(env or {})},
        )

    def wait_ready(self, timeout_s: float = STARTUP_TIMEOUT_S) -> None:
        def recording() -> bool:
            assert self.process.poll() is None, self.log.read_text()
            return "recording" in self.log.read_text()

        try:
            wait_until(recording, timeout_s, "the ingest to log 'recording'")
        except AssertionError:
            self.process.kill()  # a test that fails here leaves no ingest running
            self.process.wait(timeout=60)
            raise AssertionError(f"ingest not ready: {self.log.read_text()}") from None

    def wait_recorded(self, counts: dict[str, int]) -> None:
        """Until its status line says it has recorded ``counts`` (messages per robot)."""
        patterns = [
            re.compile(rf"(?<![\w/]){re.escape(robot)} \d+ msg/s \({count}\)")
            for robot, count in counts.items()
        ]

        def recorded() -> bool:
            assert self.process.poll() is None, self.log.read_text()
            lines = self.log.read_text().splitlines()
            return any(all(p.search(line) for p in patterns) for line in lines)

        wait_until(recorded, what=f"the ingest to log {counts} recorded")

    def stop(self, sig: int = signal.SIGTERM) -> int:
        self.process.send_signal(sig)
        code = self.process.wait(timeout=60)
        self._stderr.close()
        return code

    def text(self) -> str:
        return self.log.read_text()


def read_mcap(path: Path):
    """Every message of a complete file: (topic, schema name, message) in file order."""
    with path.open("rb") as stream:
        return [
            (channel.topic, schema.name if schema else "", message)
            for schema, channel, message in make_reader(stream).iter_messages(log_time_order=False)
        ]


def doctor(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [PYMCAP, "doctor", str(path)], capture_output=True, text=True, check=False
    )


class Tools:
    """The helpers above, handed to tests as one fixture (test modules cannot import conftest)."""

    free_port = staticmethod(free_port)
    wait_until = staticmethod(wait_until)
    published = staticmethod(published)
    read_mcap = staticmethod(read_mcap)
    doctor = staticmethod(doctor)
    IngestProcess = IngestProcess

    def __init__(self, tmp_path: Path):
        self.tmp_path = tmp_path

    def publish(self, spec: dict, *, wait: bool = True):
        return run_publisher(spec, self.tmp_path, wait=wait)

    def ingest(self, *args: str, env: dict | None = None) -> IngestProcess:
        return IngestProcess(self.tmp_path, *args, env=env)


@pytest.fixture
def tools(tmp_path):
    return Tools(tmp_path)


class LocalPublisher:
    """A Zenoh session in the test process that publishes like a robot (BLOCK, matched)."""

    def __init__(self, endpoint: str):
        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("listen/endpoints", "[]")
        config.insert_json5("connect/endpoints", json.dumps([endpoint]))
        config.insert_json5("scouting/multicast/enabled", "false")
        self.session = zenoh.open(config)
        self._publishers = {}

    def put(self, key: str, payload: bytes, attachment: bytes | None = None) -> None:
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self.session.declare_publisher(
                key, congestion_control=zenoh.CongestionControl.BLOCK
            )
            wait_until(lambda: publisher.matching_status.matching, what=f"a subscriber of {key}")
            self._publishers[key] = publisher
        if attachment is None:
            publisher.put(payload)
        else:
            publisher.put(payload, attachment=attachment)

    def close(self) -> None:
        self.session.close()


@pytest.fixture
def local_publisher(endpoint):
    publisher = LocalPublisher(endpoint)
    yield publisher
    publisher.close()
