"""Rotation by size and by duration; every part finished, catalogued and continuous."""

from __future__ import annotations

import time

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from cprim.pipeline.logs import ros2
from cprim.services.ingest.recorder import Recorder
from cprim.services.ingest.settings import load_settings
from cprim.services.registry import Catalog

KEY = "0/robot_3/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/RIHS01_x"
POSE_KEY = "0/robot_3/tcp_pose/geometry_msgs::msg::dds_::PoseStamped_/RIHS01_x"


class Clock:
    """Monotonic seconds that pass only when the test advances them (whole seconds: no ties)."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s

    def advance(self, seconds: float) -> None:
        self.now_s += seconds


def payload(k: int) -> bytes:
    return ros2.serialize_wrench_stamped(k + 1, "base", [k, 0, 0], [0, 0, 0])


def messages(path):
    with path.open("rb") as stream:
        return [message for _s, _c, message in make_reader(stream).iter_messages()]


@pytest.mark.parametrize("by", ["size", "duration"])
def test_rotation_splits_the_session_into_finished_parts(tmp_path, by, tools):
    data_dir = tmp_path / "data"
    data_dir.mkdir()
    limits = {"rotate_bytes": 40_000} if by == "size" else {"rotate_s": 3.0}
    settings = load_settings(data_dir=data_dir, listen=[], chunk_bytes=4096, **limits)
    clock = Clock()
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog, clock=clock)
        pose = ros2.serialize_pose_stamped(1, "base", [0, 0, 0], [0, 0, 0, 1])
        for k in range(3000):
            assert recorder.record(KEY, payload(k), None, time.time_ns())
            if k == 10:
                assert recorder.record(POSE_KEY, pose, None, time.time_ns())
            if k % 200 == 0:
                recorder.flush_pass()
                if by == "duration":
                    clock.advance(1.0)
        recorder.close()
        logs = catalog.list()
    files = sorted(data_dir.glob("robot_3/*.mcap"))
    assert len(files) >= 3
    assert [f.name.rsplit("_", 1)[1] for f in files] == [f"{n:03d}.mcap" for n in range(len(files))]
    assert sorted(log.path for log in logs) == [str(f) for f in files]
    assert {log.status for log in logs} == {"closed"}
    sequences = []
    for path in files:
        wrenches = [m for m in messages(path) if m.channel_id and len(m.data) == len(payload(0))]
        sequences += [m.sequence for m in wrenches]
    assert sequences == list(range(3000))  # one counter across parts: nothing lost or doubled
    assert sum(log.message_counts.get("/robot_3/ft_sensor/wrench", 0) for log in logs) == 3000
    assert sum(log.message_counts.get("/robot_3/tcp_pose", 0) for log in logs) == 1
    if by == "size":
        assert all(f.stat().st_size < 40_000 + 30_000 for f in files)  # checked every pass
    for path in (files[0], files[-1]):
        assert tools.doctor(path).returncode == 0
    with AnyReader(files, default_typestore=ros2.typestore()) as reader:
        assert sum(1 for _ in reader.messages()) == 3001


TEACH_KEY = "0/robot_3/teach/events/cprim_msgs::msg::dds_::TeachEvent_/RIHS01_x"


def teach(event: str, t_ns: int) -> bytes:
    message = ros2.typestore().types[ros2.TEACH_EVENT](
        header=ros2.typestore().types["std_msgs/msg/Header"](
            stamp=ros2.typestore().types["builtin_interfaces/msg/Time"](
                sec=t_ns // 10**9, nanosec=t_ns % 10**9
            ),
            frame_id="base",
        ),
        event=event,
        label="funnel",
    )
    return bytes(ros2.typestore().serialize_cdr(message, ros2.TEACH_EVENT))


@pytest.mark.parametrize("rotate", [True, False])
def test_rotation_after_each_teach_stop_closes_every_demonstration(tmp_path, rotate):
    data_dir = tmp_path / "data"
    data_dir.mkdir()
    # A rotation waits half a flush interval (1 s) after a stop.
    settings = load_settings(
        data_dir=data_dir, listen=[], flush_interval_s=2.0, rotate_on_teach_stop=rotate
    )
    clock = Clock()
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog, clock=clock)
        for demo in range(3):
            assert recorder.record(TEACH_KEY, teach("start", 10**9 * (demo + 1)), None, 1)
            for k in range(20):
                assert recorder.record(KEY, payload(k), None, time.time_ns())
            assert recorder.record(TEACH_KEY, teach("stop", 10**9 * (demo + 1) + 5), None, 2)
            assert recorder.record(KEY, payload(99), None, time.time_ns())  # in flight
            recorder.flush_pass()  # too early: the in-flight sample stays with its demonstration
            if demo != 1:  # after demonstration 1 the next start comes at once
                clock.advance(2.0)
                recorder.flush_pass()
        closed_before_stop = [log for log in catalog.list() if log.status == "closed"]
        recorder.close()
        logs = catalog.list()
        events = {log.id: catalog.teach_events(log.id) for log in logs}
    if not rotate:
        assert closed_before_stop == []
        assert len(logs) == 1
        assert [e.event for e in events[logs[0].id]] == ["start", "stop"] * 3
        return
    assert len(closed_before_stop) == 3  # learnable before the ingest stops
    assert len(logs) == 3  # a file is opened by the next sample, so none is left empty
    for log in logs:
        assert [e.event for e in events[log.id]] == ["start", "stop"]
        assert log.message_counts["/robot_3/ft_sensor/wrench"] == 21
