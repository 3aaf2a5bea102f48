"""An executing robot is not recorded unless asked; an idle stream's file is rotated."""

from __future__ import annotations

import time

import pytest

from cprim.pipeline.logs import ros2
from cprim.services.ingest.recorder import Recorder
from cprim.services.ingest.service import Ingest
from cprim.services.ingest.settings import load_settings
from cprim.services.registry import Catalog
from cprim.services.robotbus import keys
from cprim.services.robotbus.messages import (
    CommandMode,
    ImpedanceCommand,
    ImpedanceCommandV2,
    serialize_command,
    serialize_command_v2,
    serialize_teach_event,
)


def wrench(k: int) -> bytes:
    return ros2.serialize_wrench_stamped(k + 1, "base", [k, 0, 0], [0, 0, 0])


def command(mode: CommandMode) -> bytes:
    return serialize_command(
        ImpedanceCommand(1, "base", mode, (0.4, 0.0, 0.3), (500.0,) * 9, (40.0,) * 9, "run-1")
    )


def command_v2(mode: CommandMode) -> bytes:
    """A 6-D command (``ImpedanceCommandV2``), as an executor of a peg primitive sends."""
    return serialize_command_v2(
        ImpedanceCommandV2(
            1,
            "base",
            mode,
            (0.0, 0.0, 0.03),
            (0.0, 0.0, 0.0, 1.0),
            (0.0, 0.0, -0.06),
            (100.0,) * 36,
            (10.0,) * 36,
            "run-6d",
        )
    )


class Clock:
    """Monotonic seconds that pass only when the test advances them."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


def test_an_executing_robot_is_left_out_until_hold(tmp_path, tools, endpoint, local_publisher):
    # The hold after the last command is wall time; 60 s so that a starved ingest does not
    # see the run end between a command and its state sample (the expiry has its own test,
    # on a clock the test sets). Commands and states are separate subscriptions, so each
    # phase waits until the watch has seen the commands that open or end it.
    settings = load_settings(
        data_dir=tmp_path / "data", listen=[endpoint], flush_interval_s=0.2, execution_hold_s=60
    )
    executing, teaching = "robot_9", "robot_8"
    with Ingest(settings) as ingest:
        watch = ingest.recorder.watch
        local_publisher.put(
            keys.publish_key(executing, keys.COMMAND), command(CommandMode.IMPEDANCE)
        )
        tools.wait_until(lambda: watch.commands[executing] == 1)
        for k in range(20):  # as an executor does: one command per state sample
            local_publisher.put(
                keys.publish_key(executing, keys.COMMAND), command(CommandMode.IMPEDANCE)
            )
            local_publisher.put(keys.publish_key(executing, keys.WRENCH), wrench(k))
            local_publisher.put(keys.publish_key(teaching, keys.WRENCH), wrench(k))
        tools.wait_until(lambda: ingest.stats().messages.get(teaching) == 20)
        tools.wait_until(lambda: ingest.stats().executing_skipped.get(executing) == 20)
        for _ in range(3):  # the end of the run
            local_publisher.put(
                keys.publish_key(executing, keys.COMMAND), command(CommandMode.HOLD)
            )
        tools.wait_until(lambda: watch.commands[executing] == 24)
        for k in range(5):
            local_publisher.put(keys.publish_key(executing, keys.WRENCH), wrench(100 + k))
        tools.wait_until(lambda: ingest.stats().messages.get(executing) == 5)
        stats = ingest.stats()
    assert stats.executing_skipped == {executing: 20}
    assert stats.problems == {}
    with Catalog(settings.catalog_url) as catalog:
        counts = {log.robot: log.message_counts for log in catalog.list()}
    assert counts == {
        executing: {f"/{executing}/ft_sensor/wrench": 5},
        teaching: {f"/{teaching}/ft_sensor/wrench": 20},
    }


@pytest.mark.parametrize("record_executing", [False, True])
def test_record_executing_records_it_and_a_lost_hold_times_out(tmp_path, record_executing):
    (tmp_path / "data").mkdir()
    settings = load_settings(
        data_dir=tmp_path / "data",
        listen=[],
        record_executing=record_executing,
        execution_hold_s=1.0,
    )
    key = keys.publish_key("robot_3", keys.WRENCH)
    t0 = time.time_ns()
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog)
        recorder.command(keys.publish_key("robot_3", keys.COMMAND), command(1), None, t0)
        during = [recorder.record(key, wrench(k), None, t0 + k * 100_000_000) for k in range(10)]
        after = recorder.record(key, wrench(10), None, t0 + 2_000_000_000)  # no HOLD came
        recorder.close()
    assert during == [record_executing] * 10
    assert after


def test_a_command_that_does_not_decode_is_counted_not_dropped(tmp_path):
    (tmp_path / "data").mkdir()
    settings = load_settings(data_dir=tmp_path / "data", listen=[], execution_hold_s=1.0)
    command_key = keys.publish_key("robot_7", keys.COMMAND)
    t0 = time.time_ns()
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog)
        recorder.command(command_key, b"\x00\x01not a command", None, t0)
        recorded = recorder.record(keys.publish_key("robot_7", keys.WRENCH), wrench(0), None, t0)
        problems = recorder.problems.by_key()
        recorder.close()
    assert recorded  # the robot does not count as executing
    assert problems == {("bad_command", command_key): 1}


def test_an_idle_stream_rotates_and_an_open_demonstration_does_not(tmp_path):
    (tmp_path / "data").mkdir()
    settings = load_settings(data_dir=tmp_path / "data", listen=[], rotate_idle_s=10.0)
    clock = Clock()
    idle, teaching = (
        keys.publish_key("robot_5", keys.WRENCH),
        keys.publish_key("robot_6", keys.WRENCH),
    )
    teach = keys.publish_key("robot_6", keys.TEACH)
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog, clock=clock)
        assert recorder.record(teach, serialize_teach_event(1, "base", "start", "a"), None, 1)
        for _part in range(3):
            for k in range(4):
                assert recorder.record(idle, wrench(k), None, time.time_ns())
                assert recorder.record(teaching, wrench(k), None, time.time_ns())
            clock.now_s += 6.0
            recorder.flush_pass()
            clock.now_s += 6.0  # 12 s since the part opened: the idle one rotates
            recorder.flush_pass()
        assert recorder.record(teach, serialize_teach_event(2, "base", "stop", "a"), None, 2)
        clock.now_s += 11.0
        recorder.flush_pass()
        logs = catalog.list()
        recorder.close()
    idle_logs = [log for log in logs if log.robot == "robot_5"]
    assert [log.status for log in idle_logs] == ["closed"] * 3
    assert [log.message_counts for log in idle_logs] == [{"/robot_5/ft_sensor/wrench": 4}] * 3
    (taught,) = [log for log in logs if log.robot == "robot_6"]
    assert taught.status == "closed"  # 11 s after its stop
    assert taught.message_counts["/robot_6/ft_sensor/wrench"] == 12


def test_a_real_idle_stream_is_rotated_and_catalogued(tmp_path, tools, endpoint, local_publisher):
    settings = load_settings(
        data_dir=tmp_path / "data", listen=[endpoint], flush_interval_s=0.2, rotate_idle_s=0.3
    )
    key = keys.publish_key("robot_4", keys.WRENCH)
    with Ingest(settings), Catalog(settings.catalog_url) as catalog:

        def closed() -> list:
            return [log for log in catalog.list() if log.status == "closed"]

        for part in range(2):
            for k in range(5):
                local_publisher.put(key, wrench(10 * part + k))
            tools.wait_until(lambda part=part: len(closed()) == part + 1, what="a rotation")
        logs = catalog.list()
    assert [log.message_counts for log in logs] == [{"/robot_4/ft_sensor/wrench": 5}] * 2
    assert len({log.path for log in logs}) == 2


def test_a_robot_receiving_6d_commands_is_left_out_until_hold(
    tmp_path, tools, endpoint, local_publisher
):
    # As the test of version 1 above, with ImpedanceCommandV2 on its own type's key; its
    # HOLD (the version byte 2 sits where version 1 has its mode) must end the execution.
    settings = load_settings(
        data_dir=tmp_path / "data", listen=[endpoint], flush_interval_s=0.2, execution_hold_s=60
    )
    robot = "peg_robot"
    key = keys.publish_key(robot, keys.COMMAND, ros_type=keys.COMMAND_V2_TYPE)
    with Ingest(settings) as ingest:
        watch = ingest.recorder.watch
        local_publisher.put(key, command_v2(CommandMode.IMPEDANCE))
        tools.wait_until(lambda: watch.commands[robot] == 1)
        for k in range(10):
            local_publisher.put(key, command_v2(CommandMode.IMPEDANCE))
            local_publisher.put(keys.publish_key(robot, keys.WRENCH), wrench(k))
        tools.wait_until(lambda: ingest.stats().executing_skipped.get(robot) == 10)
        for _ in range(3):
            local_publisher.put(key, command_v2(CommandMode.HOLD))
        tools.wait_until(lambda: watch.commands[robot] == 14)
        for k in range(4):
            local_publisher.put(keys.publish_key(robot, keys.WRENCH), wrench(100 + k))
        tools.wait_until(lambda: ingest.stats().messages.get(robot) == 4)
        stats = ingest.stats()
    assert stats.executing_skipped == {robot: 10}
    assert stats.problems == {}


def test_a_6d_command_that_does_not_decode_is_counted(tmp_path):
    (tmp_path / "data").mkdir()
    settings = load_settings(data_dir=tmp_path / "data", listen=[], execution_hold_s=1.0)
    command_key = keys.publish_key("robot_7", keys.COMMAND, ros_type=keys.COMMAND_V2_TYPE)
    truncated = command_v2(CommandMode.IMPEDANCE)[:60]  # the version byte, then cut short
    t0 = time.time_ns()
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog)
        recorder.command(command_key, truncated, None, t0)
        recorded = recorder.record(keys.publish_key("robot_7", keys.WRENCH), wrench(0), None, t0)
        problems = recorder.problems.by_key()
        recorder.close()
    assert recorded
    assert problems == {("bad_command", command_key): 1}
