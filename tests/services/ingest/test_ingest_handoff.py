"""The queue handoff (bounded, blocking, drops counted) and the status line."""

from __future__ import annotations

import io
import threading
import time

from helpers import wait_until
from rich.console import Console

from cprim.services.ingest.session import Handoff, writer_loop
from cprim.services.ingest.status import IngestStats, StatusReporter, status_line


def test_a_full_queue_blocks_the_producer_until_the_writer_takes():
    handoff = Handoff(capacity=4, timeout_s=5)
    for k in range(4):
        assert handoff.put("k", b"x", None, k)
    done = threading.Event()

    def producer():
        handoff.put("k", b"x", None, 4)
        done.set()

    thread = threading.Thread(target=producer)
    thread.start()
    assert not done.wait(0.2)  # blocked: the queue is full
    assert [item[3] for item in handoff.take(0.1)] == [0, 1, 2, 3]
    assert done.wait(60)  # the take unblocks it (60 s: a loaded machine is slow, not wrong)
    thread.join()
    assert [item[3] for item in handoff.take(0.1)] == [4]
    assert handoff.dropped == 0


def test_full_too_long_or_closed_is_a_counted_drop():
    handoff = Handoff(capacity=1, timeout_s=0.1)
    assert handoff.put("k", b"x", None, 0)
    started = time.monotonic()
    assert not handoff.put("k", b"x", None, 1)
    assert time.monotonic() - started >= 0.1
    handoff.close()
    assert not handoff.put("k", b"x", None, 2)
    assert handoff.dropped == 2
    assert [item[3] for item in handoff.take(1.0)] == [0]  # what was queued is still taken


def test_the_writer_records_everything_then_stops():
    handoff = Handoff(capacity=8, timeout_s=5)
    recorded = []
    writer = threading.Thread(
        target=writer_loop, args=(handoff, lambda *item: recorded.append(item[3]), 0.01)
    )
    writer.start()
    for k in range(1000):
        assert handoff.put("k", b"x", None, k)
    handoff.close()
    writer.join(timeout=60)
    assert recorded == list(range(1000))


def test_status_line_and_log_reporter(caplog):
    before = IngestStats(messages={"robot_1": 100})
    after = IngestStats(
        messages={"robot_1": 600, "robot_2": 50}, rejected=3, dropped=0, open_files=2
    )
    line = status_line(after, before, 0.5)
    assert line == (
        "robot_1 1000 msg/s (600) | robot_2 100 msg/s (50) | rejected 3 | dropped 0 | files 2"
    )
    assert status_line(IngestStats(), IngestStats(), 1.0).startswith("waiting for samples")
    caplog.set_level("INFO", logger="cprim.ingest")
    console = Console(file=io.StringIO(), force_terminal=False)
    reporter = StatusReporter(lambda: after, interval_s=0.05, console=console)
    reporter.start()
    wait_until(lambda: any("robot_1" in record.getMessage() for record in caplog.records))
    reporter.stop()
    (line, *_) = [r.getMessage() for r in caplog.records if "robot_1" in r.getMessage()]
    assert "robot_1" in line
    assert "robot_2" in line
    assert line.endswith("| rejected 3 | dropped 0 | files 2")
