"""Helpers of the executor tests (imported by name: the conftest puts this folder on sys.path)."""

import contextlib
import json
import os
import subprocess
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from harness.launch import CPRIM, ServerProcess, free_port
from helpers import wait_until

from cprim.pipeline.learn import learn
from cprim.pipeline.logs.ros2 import serialize_pose_stamped, serialize_wrench_stamped
from cprim.schemas.api import DemonstrationRef
from cprim.services.client import Client
from cprim.services.robotbus.keys import (
    COMMAND,
    POSE,
    WRENCH,
    publish_key,
    status_key,
    subscribe_key,
)
from cprim.services.robotbus.messages import CommandMode, deserialize_command
from cprim.services.robotbus.session import RmwPublisher, open_session
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.robot import RobotParams, SimRobot
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import demonstrate

ROBOT = "sim_robot"


@dataclass
class FakeState:
    """What a fake backend's ``read_state`` returns (the executor's ``BackendState``)."""

    time_s: float
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    force_n: np.ndarray


def sim_learn(name: str):
    """The primitive learned from the cell's two default demonstrations of scene ``name``."""
    scene = build_scene(name)
    cell = Cell(scene, CellParams())
    demos = [
        demonstrate(cell, start, np.random.default_rng(i)).demonstration
        for i, start in enumerate(scene.demonstration_starts_m(2))
    ]
    return learn(demos)


def free_endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


def dead_url() -> str:
    """An http URL on a loopback port where nothing listens (connection refused)."""
    return "http://" + free_endpoint().removeprefix("tcp/")


@dataclass
class Api:
    """A live server, an admin client, a robot token and the uploaded demonstrations."""

    server: ServerProcess
    client: Client
    token: str
    log_ids: list[str]

    @property
    def url(self) -> str:
        return self.server.url

    def learn(self, name: str) -> str:
        """Learn version 1 of ``name`` from the uploaded demonstrations; ``name``."""
        demonstrations = [DemonstrationRef(log_id=i) for i in self.log_ids]
        version = self.client.primitives.learn(name, demonstrations, wait_s=60.0)
        assert (version.name, version.number) == (name, 1)
        return name

    def executions(self, name: str, version: int = 1) -> list[dict]:
        """The stored reports of a version, newest first, in their JSON form."""
        listed = self.client.executions.list(name, version).executions
        return [execution.model_dump(mode="json") for execution in listed]


@dataclass
class RunningRobot:
    """A started simulated robot and the endpoint it listens on."""

    sim: SimRobot
    endpoint: str

    def request_stop(self):
        """End the robot's loop: it stops publishing (its session stays open)."""
        self.sim.request_stop()

    def status(self) -> dict:
        """The robot's ``sim/status``, asked over Zenoh."""
        session = open_session("peer", [], [self.endpoint])
        try:
            wait_until(session.info.peers_zid, what="a connection to the robot")
            replies = list(session.get(status_key(ROBOT), timeout=5.0))
            assert replies, "no reply to sim/status"
            assert replies[0].ok is not None, replies[0].err.payload.to_bytes()
            return json.loads(replies[0].ok.payload.to_bytes())
        finally:
            session.close()


@contextlib.contextmanager
def sim_robot(endpoint: str, *, scene: str = "funnel", real_time_factor: float = 2.0):
    """The simulated robot `sim_robot`, listening on ``endpoint`` (its loop on a thread)."""
    sim = SimRobot(
        ROBOT,
        scene,
        params=RobotParams(real_time_factor=real_time_factor),
        listen=[endpoint],
        connect=[],
    )
    sim.open()
    sim.start()
    try:
        yield RunningRobot(sim, endpoint)
    finally:
        sim.close()


@dataclass
class Observer:
    """A peer that listens on its own endpoint and keeps every command it sees."""

    endpoint: str
    commands: list = field(default_factory=list)
    arrivals: list = field(default_factory=list)

    def __post_init__(self):
        self.session = open_session("peer", [self.endpoint], [])
        self._lock = threading.Lock()
        self.subscriber = self.session.declare_subscriber(
            subscribe_key(ROBOT, COMMAND), self._on_command
        )

    def _on_command(self, sample):
        command = deserialize_command(sample.payload.to_bytes())
        with self._lock:
            self.commands.append(command)
            self.arrivals.append(time.monotonic())

    def seen(self):
        with self._lock:
            return list(self.commands), list(self.arrivals)

    def wait_for(self, count: int, mode=CommandMode.IMPEDANCE):
        wait_until(
            lambda: sum(c.mode is mode for c in self.seen()[0]) >= count,
            what=f"{count} {mode.name} commands",
        )

    def close(self):
        self.subscriber.undeclare()
        self.session.close()


class StatePublisher:
    """A robot without the simulated robot's services: state at 100 Hz, nothing else."""

    def __init__(self, endpoint: str, position_m=(0.0, 0.0, 0.05)):
        self.session = open_session("peer", [endpoint], [])
        self.wrench = RmwPublisher(self.session, publish_key(ROBOT, WRENCH), b"w" * 16)
        self.pose = RmwPublisher(self.session, publish_key(ROBOT, POSE), b"p" * 16)
        self.position = np.array(position_m, dtype=float)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self):
        quaternion = np.array([0.0, 0.0, 0.0, 1.0])
        while not self._stop.is_set():
            stamp = time.time_ns()
            self.wrench.put(serialize_wrench_stamped(stamp, "base", np.zeros(3), np.zeros(3)))
            self.pose.put(serialize_pose_stamped(stamp, "base", self.position, quaternion))
            time.sleep(0.01)

    def close(self):
        self._stop.set()
        self._thread.join(5)
        self.wrench.undeclare()
        self.pose.undeclare()
        self.session.close()


def cprim_env(tmp_path, **extra) -> dict:
    """The environment of a `cprim` subprocess: HOME and the cache in the tmp path."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("CPRIM_")}
    env.update({"HOME": str(tmp_path / "home"), "CPRIM_CACHE_DIR": str(tmp_path / "cache")})
    env.update(extra)
    return env


def cprim(tmp_path, *args: str, env=None, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
    """Run `cprim ARGS` to completion (text output)."""
    return subprocess.run(
        [*CPRIM, *args],
        capture_output=True,
        text=True,
        env=cprim_env(tmp_path, **(env or {})),
        timeout=timeout_s,
        check=False,
    )


def cprim_process(tmp_path, *args: str, env=None) -> subprocess.Popen:
    """Start `cprim ARGS` (text pipes)."""
    return subprocess.Popen(
        [*CPRIM, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=cprim_env(tmp_path, **(env or {})),
    )


def error_line(result: subprocess.CompletedProcess) -> str:
    """The one `cprim: error: ...` line of a failed command (asserting there is one line)."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("cprim: error: ")]
    assert len(errors) == 1, result.stderr
    return errors[0]


__all__ = [
    "CPRIM",
    "ROBOT",
    "Api",
    "Observer",
    "RunningRobot",
    "StatePublisher",
    "cprim",
    "cprim_env",
    "cprim_process",
    "dead_url",
    "error_line",
    "free_endpoint",
    "sim_robot",
    "wait_until",
]
