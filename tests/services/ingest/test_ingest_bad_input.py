"""Bad input reaches a running ingest over real Zenoh: counted, logged once, nothing valid lost.

Payloads that are not CDR or are cut short, a type the topic does not carry, a type nobody
knows, a namespace that is not a ROS name, out-of-order and duplicate publish times, a robot
flooding its key, and a disk that fills up.
"""

from __future__ import annotations

import errno
import logging
import threading
import time
from pathlib import Path
from typing import ClassVar

import pytest
from rosbags.typesys import Stores, get_typestore
from zenoh.ext import Int64, UInt8, z_serialize

from cprim.services.ingest.logfile import OsFile
from cprim.services.ingest.recorder import Recorder
from cprim.services.ingest.service import Ingest
from cprim.services.ingest.settings import load_settings
from cprim.services.registry import Catalog

STORE = get_typestore(Stores.ROS2_HUMBLE)
HASH = "RIHS01_" + "cd" * 32
WRENCH = f"0/robot_1/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/{HASH}"
POSE = f"0/robot_1/tcp_pose/geometry_msgs::msg::dds_::PoseStamped_/{HASH}"
GID = [UInt8(b) for b in range(16)]


def wrench(seq: int, frame_id: str = "base") -> bytes:
    types = STORE.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=seq, nanosec=0), frame_id=frame_id
    )
    vector3 = types["geometry_msgs/msg/Vector3"]
    message = types["geometry_msgs/msg/WrenchStamped"](
        header=header,
        wrench=types["geometry_msgs/msg/Wrench"](
            force=vector3(float(seq), 0.0, 0.0), torque=vector3(0.0, 0.0, 0.0)
        ),
    )
    return bytes(STORE.serialize_cdr(message, "geometry_msgs/msg/WrenchStamped"))


def pose(seq: int) -> bytes:
    types = STORE.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=seq, nanosec=0), frame_id="base"
    )
    message = types["geometry_msgs/msg/PoseStamped"](
        header=header,
        pose=types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=float(seq)),
            orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )
    return bytes(STORE.serialize_cdr(message, "geometry_msgs/msg/PoseStamped"))


def attachment(seq: int, t_ns: int) -> bytes:
    return z_serialize((Int64(seq), Int64(t_ns), GID)).to_bytes()


def messages_of(data_dir: Path, tools, topic: str) -> list:
    found = []
    for path in sorted(data_dir.glob("*/*.mcap")):
        found += [m for t, _s, m in tools.read_mcap(path) if t == topic]
    return found


@pytest.mark.parametrize("handoff", ["lock", "queue"])
def test_bad_payloads_and_keys_are_counted_logged_once_and_skipped(
    handoff, tools, endpoint, local_publisher, caplog
):
    caplog.set_level(logging.WARNING, logger="cprim.ingest")
    data_dir = tools.tmp_path / "data"
    settings = load_settings(
        data_dir=data_dir,
        listen=[endpoint],
        keys=["*/**/ft_sensor/wrench/**", "*/**/tcp_pose/**", "*/**/joint_cmd/**"],
        handoff=handoff,
        flush_interval_s=0.2,
    )
    bad = {
        "not_cdr": (WRENCH, b"hello, not CDR"),
        "truncated": (WRENCH, wrench(0, "base_link")[:-5]),
        "size_mismatch": (WRENCH, wrench(0) + bytes(8)),
        "unexpected_type": (
            f"0/robot_1/ft_sensor/wrench/geometry_msgs::msg::dds_::PoseStamped_/{HASH}",
            pose(0),
        ),
        "unknown_type": (f"0/robot_1/joint_cmd/foo_msgs::msg::dds_::Bar_/{HASH}", b"\0\1\0\0"),
        "bad_namespace": (
            f"0/9robot/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/{HASH}",
            wrench(0),
        ),
    }
    with Ingest(settings) as ingest:
        t0 = time.time_ns()
        times = [t0 + k * 1000 for k in range(60)]
        times[20] = times[10]  # out of order
        times[30] = times[29]  # duplicate
        valid = []
        for seq, t_ns in enumerate(times):
            payload = wrench(seq)
            local_publisher.put(WRENCH, payload, attachment(seq, t_ns))
            valid.append((seq, t_ns, payload))
            if seq % 10 == 5:
                for key, junk in bad.values():
                    local_publisher.put(key, junk, attachment(seq, t_ns))
        local_publisher.put(POSE, pose(1), b"not an attachment")
        tools.wait_until(lambda: ingest.stats().total == 61 and ingest.stats().rejected == 36)
        problems = ingest.stats().problems
    for kind in bad:
        assert problems[kind] == 6, (kind, problems)
    assert problems["out_of_order_time"] == 1
    assert problems["duplicate_time"] == 1
    assert problems["bad_attachment"] == 1
    assert "dropped_backpressure" not in problems

    recorded = messages_of(data_dir, tools, "/robot_1/ft_sensor/wrench")
    assert [(m.sequence, m.publish_time, m.data) for m in recorded] == valid
    (pose_message,) = messages_of(data_dir, tools, "/robot_1/tcp_pose")
    assert pose_message.publish_time == pose_message.log_time  # no usable attachment
    for kind, (key, _junk) in bad.items():
        logged = [r.getMessage() for r in caplog.records if r.getMessage().startswith(kind + " ")]
        assert len(logged) == 1, (kind, logged)
        assert key in logged[0]


def test_a_flooding_robot_costs_the_others_nothing(tools, tmp_path, endpoint, local_publisher):
    data_dir = tmp_path / "data"
    settings = load_settings(
        data_dir=data_dir, listen=[endpoint], flood_msgs_per_s=500, flush_interval_s=0.2
    )
    flood_key = WRENCH.replace("robot_1", "robot_9")
    calm_key = WRENCH.replace("robot_1", "robot_2")
    flood_payload = wrench(1)
    with Ingest(settings) as ingest:
        local_publisher.put(flood_key, flood_payload)
        local_publisher.put(calm_key, wrench(0), attachment(0, time.time_ns()))

        def flood():
            for _ in range(6000):
                local_publisher.put(flood_key, flood_payload)

        flooder = threading.Thread(target=flood)
        flooder.start()
        for seq in range(1, 40):
            # Spread the calm robot over the flood: each sample once the ingest has taken
            # another 150 of the flood's 6000.
            tools.wait_until(lambda seq=seq: ingest.stats().messages.get("robot_9", 0) >= 150 * seq)
            local_publisher.put(calm_key, wrench(seq), attachment(seq, time.time_ns()))
        flooder.join()
        tools.wait_until(lambda: ingest.stats().total == 6001 + 40)
        stats = ingest.stats()
    assert stats.messages == {"robot_9": 6001, "robot_2": 40}
    assert stats.problems.get("flood", 0) >= 1
    assert stats.dropped == 0
    calm = messages_of(data_dir, tools, "/robot_2/ft_sensor/wrench")
    assert [m.sequence for m in calm] == list(range(40))


class FillingDisk:
    """A file target whose disk is full after ``limit`` bytes, until :meth:`free`."""

    instances: ClassVar[list[FillingDisk]] = []

    def __init__(self, path: Path, limit: int):
        self._file = OsFile(path)
        self._room = limit
        self.refused = 0
        FillingDisk.instances.append(self)

    def write(self, data):
        if self._room <= 0:
            self.refused += 1
            raise OSError(errno.ENOSPC, "No space left on device")
        take = min(len(data), self._room)
        written = self._file.write(data[:take])
        self._room -= written
        return written

    def free(self):
        self._room = 1 << 40

    def sync(self):
        self._file.sync()

    def close(self):
        self._file.close()


def full_disk_problems(ingest: Ingest) -> int:
    return ingest.stats().problems.get("disk_full", 0)


def test_a_full_disk_loses_nothing_once_space_returns(tools, tmp_path, endpoint, local_publisher):
    data_dir = tmp_path / "data"
    settings = load_settings(data_dir=data_dir, listen=[endpoint], flush_interval_s=0.2)
    FillingDisk.instances.clear()
    with Ingest(settings, opener=lambda path: FillingDisk(path, limit=20_000)) as ingest:
        sent = []
        for seq in range(3000):
            payload = wrench(seq)
            local_publisher.put(WRENCH, payload, attachment(seq, time.time_ns()))
            sent.append(payload)
        tools.wait_until(lambda: ingest.stats().total == 3000)
        (disk,) = FillingDisk.instances
        # Flush passes retry against the full disk: wait until two were refused.
        tools.wait_until(lambda: disk.refused >= 2 and full_disk_problems(ingest) >= 2)
        disk.free()
    (path,) = data_dir.glob("robot_1/*.mcap")
    assert tools.doctor(path).returncode == 0
    assert [m.data for m in messages_of(data_dir, tools, "/robot_1/ft_sensor/wrench")] == sent
    with Catalog(settings.catalog_url) as catalog:
        (row,) = catalog.list()
    assert row.status == "closed"
    assert row.message_counts["/robot_1/ft_sensor/wrench"] == 3000


def test_a_disk_still_full_at_stop_leaves_a_recoverable_file(tools, tmp_path):
    data_dir = tmp_path / "data"
    data_dir.mkdir()
    settings = load_settings(data_dir=data_dir, listen=[], flush_interval_s=0.2)
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog, opener=lambda path: FillingDisk(path, limit=30_000))
        for seq in range(2000):
            assert recorder.record(WRENCH, wrench(seq), attachment(seq, seq + 1), seq + 1)
            if seq % 100 == 0:
                recorder.flush_pass()
        recorder.close()
        (row,) = catalog.list()
        assert row.status == "failed"
        assert recorder.problems.by_kind()["disk_full"] >= 1
    restart = load_settings(data_dir=data_dir, listen=[])
    with Ingest(restart) as ingest:
        (recovered,) = ingest.recovered
    assert 0 < recovered.messages < 2000
    assert tools.doctor(recovered.path).returncode == 0
    with Catalog(settings.catalog_url) as catalog:
        assert catalog.get(row.id).status == "recovered"


def test_a_buffer_full_too_long_is_a_counted_drop(tmp_path):
    (tmp_path / "data").mkdir()
    settings = load_settings(
        data_dir=tmp_path / "data",
        listen=[],
        max_pending_bytes=1 << 20,
        backpressure_timeout_s=0.2,
        chunk_bytes=8 << 20,
        compression="none",
    )
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog, opener=lambda path: FillingDisk(path, limit=0))
        big = wrench(0, "x" * 100_000)
        results = [recorder.record(WRENCH, big, None, k + 1) for k in range(12)]
        recorder.flush_pass()  # the open chunk goes to the (refused) file: the buffer fills
        started = time.monotonic()
        assert not recorder.record(WRENCH, big, None, 100)
        assert time.monotonic() - started >= 0.2
        assert all(results)
        assert recorder.problems.by_kind()["dropped_backpressure"] == 1
        recorder.close()
