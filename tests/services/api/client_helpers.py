"""Helpers of the client tests: logs a teacher marked with teach events, and `cprim` runs."""

import os
import subprocess
from pathlib import Path

import numpy as np
from harness.launch import CPRIM, free_port
from mcap.writer import CompressionType, Writer

from cprim.pipeline.logs import ros2
from cprim.services.robotbus.messages import serialize_teach_event

#: 2026-01-01T00:00:00Z: the teaching sessions' clock starts here (ns since the epoch).
T0_NS = 1_767_225_600 * 10**9
HOUR_NS = 3600 * 10**9


def write_taught_mcap(path: Path, demo, *, robot: str, label: str, t0_ns: int) -> Path:
    """``demo`` as a ROS 2 MCAP log of ``robot`` from ``t0_ns`` on, as the ingest records a
    teaching session: a teach ``start``, the demonstration, its ``stop``, and a discarded
    try after it (which makes no segment)."""
    first = min(int(demo.pose_t_ns[0]), int(demo.wrench_t_ns[0]))
    shift = t0_ns - first
    last = max(int(demo.pose_t_ns[-1]), int(demo.wrench_t_ns[-1])) + shift
    n_pose, n_wrench = len(demo.pose_t_ns), len(demo.wrench_t_ns)
    orientations = demo.orientation_xyzw
    if orientations is None:
        orientations = np.tile([0.0, 0.0, 0.0, 1.0], (n_pose, 1))
    torques = demo.torque_nm if demo.torque_nm is not None else np.zeros((n_wrench, 3))
    messages = []
    for t_ns, position, orientation in zip(
        demo.pose_t_ns, demo.position_m, orientations, strict=True
    ):
        data = ros2.serialize_pose_stamped(int(t_ns) + shift, demo.frame_id, position, orientation)
        messages.append((int(t_ns) + shift, "pose", data))
    for t_ns, force, torque in zip(demo.wrench_t_ns, demo.force_n, torques, strict=True):
        data = ros2.serialize_wrench_stamped(int(t_ns) + shift, demo.frame_id, force, torque)
        messages.append((int(t_ns) + shift, "wrench", data))
    marks = [(t0_ns, "start", label), (last, "stop", label)]
    marks += [(last + 1, "start", label), (last + 2, "discard", "")]
    for t_ns, event, text in marks:
        messages.append((t_ns, "events", serialize_teach_event(t_ns, "", event, text)))
    messages.sort(key=lambda item: item[0])
    with path.open("wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="compliant-primitives tests")
        writer.add_metadata("cprim", {"robot": robot, "recorder": "tests"})
        channels = {}
        for key, msgtype, topic in (
            ("pose", ros2.POSE_STAMPED, "/tcp_pose"),
            ("wrench", ros2.WRENCH_STAMPED, "/ft_sensor/wrench"),
            ("events", ros2.TEACH_EVENT, "/teach/events"),
        ):
            schema = writer.register_schema(
                name=msgtype, encoding=ros2.SCHEMA_ENCODING, data=ros2.msgdef(msgtype).encode()
            )
            channels[key] = writer.register_channel(
                topic=topic, message_encoding=ros2.MESSAGE_ENCODING, schema_id=schema
            )
        for sequence, (t_ns, key, data) in enumerate(messages):
            writer.add_message(
                channels[key], log_time=t_ns, data=data, publish_time=t_ns, sequence=sequence
            )
        writer.finish()
    return path


def dead_url() -> str:
    """An http URL on a loopback port where nothing listens (connection refused)."""
    return f"http://127.0.0.1:{free_port()}"


def cprim(tmp_path: Path, *args: str, env=None, timeout_s: float = 120.0):
    """Run `cprim ARGS` to completion (text output), with no CPRIM_* variable but ``env``."""
    clean = {k: v for k, v in os.environ.items() if not k.startswith("CPRIM_")}
    clean.update({"HOME": str(tmp_path / "home"), **(env or {})})
    return subprocess.run(
        [*CPRIM, *args],
        capture_output=True,
        text=True,
        env=clean,
        timeout=timeout_s,
        check=False,
    )
