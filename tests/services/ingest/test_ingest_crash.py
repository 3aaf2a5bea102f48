"""`kill -9` in the middle of a recording, then a restart: the file is recovered.

Loss is bounded by the flush interval: every message published more than one flush
interval before the kill is in the recovered file, byte for byte.
"""

from __future__ import annotations

import re
import signal
import time
from pathlib import Path

from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from cprim.pipeline.logs import ros2
from cprim.services.registry import Catalog

FLUSH_INTERVAL_S = 1.0
STAMP = re.compile(r'"ts": (\d+)')


def stamps_so_far(path: Path) -> list[int]:
    """The stamps of the complete lines the publisher has written out so far (cheaply)."""
    text = path.read_text() if path.exists() else ""
    return [int(ts) for ts in STAMP.findall(text, 0, text.rfind("\n") + 1)]


def test_kill_9_then_restart_recovers_within_the_flush_bound(tools, tmp_path, endpoint):
    data_dir = tmp_path / "data"
    args = ("--data-dir", str(data_dir), "--listen", endpoint)
    env = {"CPRIM_FLUSH_INTERVAL_S": str(FLUSH_INTERVAL_S)}
    ingest = tools.ingest(*args, env=env)
    ingest.wait_ready()
    out = tmp_path / "published.jsonl"
    stop_file = tmp_path / "stop-publishing"
    publisher = tools.publish(
        {
            "connect": endpoint,
            "robots": ["robot_1"],
            "count": 0,
            "rate_hz": 400,
            "out": str(out),
            "stop_file": str(stop_file),
        },
        wait=False,
    )
    # Kill mid-recording, once the publisher has sent well over 500 messages more than a
    # flush interval (and a margin) ago: those must all survive the kill.
    margin_ns = int(1.5 * FLUSH_INTERVAL_S * 1e9)
    tools.wait_until(
        lambda: sum(ts < time.time_ns() - margin_ns for ts in stamps_so_far(out)) >= 600,
        timeout_s=60,
    )
    kill_ns = time.time_ns()
    ingest.process.send_signal(signal.SIGKILL)
    ingest.process.wait(timeout=10)
    stop_file.touch()
    publisher.wait_published()
    publisher.finish()

    (path,) = data_dir.glob("robot_1/*.mcap")
    crashed_bytes = path.stat().st_size
    catalog = Catalog(f"sqlite:///{data_dir / 'catalog.sqlite'}")
    (row,) = catalog.list()
    assert row.status == "recording"

    restarted = tools.ingest(*args, env=env)
    restarted.wait_ready()
    assert restarted.stop() == 0
    assert f"recovered {path}" in restarted.text()

    assert tools.doctor(path).returncode == 0, tools.doctor(path).stdout
    with path.open("rb") as stream:
        reader = make_reader(stream)
        names = [m.name for m in reader.iter_metadata()]
        assert names == ["cprim", "cprim_recovery"]
    recovered = {}
    for topic, _schema, message in tools.read_mcap(path):
        recovered.setdefault(topic, {})[message.sequence] = message
    sent = [item for item in tools.published(out) if item["topic"] != "/robot_1/teach/events"]
    bound_ns = kill_ns - int(FLUSH_INTERVAL_S * 1e9)
    must_have = [item for item in sent if item["ts"] < bound_ns]
    assert len(must_have) > 500
    for item in must_have:
        message = recovered[item["topic"]][item["seq"]]
        assert message.data == bytes.fromhex(item["payload"])
        assert message.publish_time == item["ts"]
    assert all(m.publish_time < kill_ns for per in recovered.values() for m in per.values())
    lost = [
        item
        for item in sent
        if item["ts"] < kill_ns and item["seq"] not in recovered[item["topic"]]
    ]
    assert all(item["ts"] >= bound_ns for item in lost)

    with AnyReader([path], default_typestore=ros2.typestore()) as bag:
        assert sum(1 for _ in bag.messages()) == sum(len(per) for per in recovered.values())

    row = catalog.get(row.id)
    assert row.status == "recovered"
    assert row.message_counts["/robot_1/ft_sensor/wrench"] == len(
        recovered["/robot_1/ft_sensor/wrench"]
    )
    assert [e.event for e in catalog.teach_events(row.id)] == ["start"]
    assert row.size_bytes == path.stat().st_size
    assert crashed_bytes > 0
    assert not list(data_dir.glob("*/*.recovering"))
    catalog.close()
