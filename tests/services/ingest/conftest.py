"""Helpers of the ingest tests: free ports, the publisher process, `cprim ingest`, readers."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import zenoh
from harness.launch import free_port
from helpers import wait_until
from mcap.reader import make_reader

HERE = Path(__file__).resolve().parent
CPRIM = str(Path(sys.executable).parent / "cprim")
PYMCAP = str(Path(sys.executable).parent / "pymcap-cli")


@pytest.fixture
def endpoint():
    return f"tcp/127.0.0.1:{free_port()}"


def run_publisher(spec: dict, tmp_path: Path, *, wait: bool = True):
    """Start tests/services/ingest/rmw_publisher.py with ``spec``; wait for it unless told."""
    spec_path = tmp_path / f"spec-{time.monotonic_ns()}.json"
    spec_path.write_text(json.dumps(spec))
    process = subprocess.Popen(
        [sys.executable, str(HERE / "rmw_publisher.py"), str(spec_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    if wait:
        out, err = process.communicate(timeout=60)
        assert process.returncode == 0, err
        assert "published" in out
    return process


def published(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


class IngestProcess:
    """`cprim ingest` as a real process; stderr goes to a file that the test can read."""

    def __init__(self, tmp_path: Path, *args: str, env: dict | None = None):
        self.log = tmp_path / f"ingest-{time.monotonic_ns()}.log"
        self._stderr = self.log.open("w")
        self.process = subprocess.Popen(
            [CPRIM, "ingest", *args],
            stdout=subprocess.DEVNULL,
            stderr=self._stderr,
            env={**os.environ, **(env or {})},
        )

    def wait_ready(self, timeout_s: float = 120) -> None:  # a loaded machine starts slowly
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if "recording" in self.log.read_text():
                return
            assert self.process.poll() is None, self.log.read_text()
            time.sleep(0.05)
        self.process.kill()  # a test that fails here leaves no ingest running
        self.process.wait(timeout=60)
        raise AssertionError(f"ingest not ready in {timeout_s} s: {self.log.read_text()}")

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
            deadline = time.monotonic() + 10
            while not publisher.matching_status.matching and time.monotonic() < deadline:
                time.sleep(0.01)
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
