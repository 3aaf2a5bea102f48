"""`cprim ingest` records what a robot on rmw_zenoh publishes: real processes, real files.

The publisher is another process that serialises with rosbags' own typestore and attaches
rmw_zenoh's attachment written with Zenoh's serializer; the files are read back by mcap and
by rosbags, checked by `pymcap-cli doctor`, and found in the catalog.
"""

from __future__ import annotations

import hashlib
import json
import re
import signal
import time
from pathlib import Path

import zenoh
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from zenoh.ext import Int64, UInt8, z_serialize

from cprim.services.registry import Catalog

ROOT = Path(__file__).resolve().parents[3]
FILE_NAME = re.compile(r"(robot_\d)_\d{8}T\d{6}Z_[0-9a-f]{8}_000\.mcap")


def independent_typestore():
    store = get_typestore(Stores.ROS2_HUMBLE)
    text = (ROOT / "schemas" / "msg" / "TeachEvent.msg").read_text()
    store.register(get_types_from_msg(text, "cprim_msgs/msg/TeachEvent"))
    return store


def test_ingest_records_rmw_zenoh_and_bridge_publishers(tools, tmp_path, endpoint):
    data_dir = tmp_path / "data"
    config = tmp_path / "ingest.toml"
    config.write_text(
        f'[ingest]\ndata_dir = "{data_dir}"\nflush_interval_s = 0.5\ncompression = "lz4"\n'
    )
    ingest = tools.ingest("--config", str(config), "--listen", endpoint)
    ingest.wait_ready()
    out = tmp_path / "published.jsonl"
    publisher = tools.publish(
        {
            "connect": endpoint,
            "robots": ["robot_1", "robot_2"],
            "count": 400,
            "rate_hz": 2000,
            "out": str(out),
            "bridge_robot": "robot_2",
        }
    )
    ingest.wait_recorded({"robot_1": 2 * 400 + 2, "robot_2": 2 * 400 + 2})
    assert ingest.stop() == 0, ingest.text()
    publisher.finish()
    sent = tools.published(out)
    assert len(sent) == 2 * (2 * 400 + 2)

    files = sorted(data_dir.glob("*/*.mcap"))
    assert [FILE_NAME.fullmatch(path.name).group(1) for path in files] == ["robot_1", "robot_2"]
    assert [path.parent.name for path in files] == ["robot_1", "robot_2"]
    recorded = {}
    for path in files:
        assert tools.doctor(path).returncode == 0, tools.doctor(path).stdout
        with path.open("rb") as stream:
            reader = make_reader(stream)
            header = reader.get_header()
            assert header.profile == "ros2"
            summary = reader.get_summary()
            assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
            for channel in summary.channels.values():
                assert channel.message_encoding == "cdr"
                assert "offered_qos_profiles" in channel.metadata
            (meta,) = [m for m in reader.iter_metadata() if m.name == "cprim"]
            assert meta.metadata["robot"] == path.parent.name
            assert meta.metadata["recorder"] == "compliant-primitives ingest"
            schemas = {s.name: s.data.decode() for s in summary.schemas.values()}
            assert "std_msgs/Header header" in schemas["geometry_msgs/msg/WrenchStamped"]
            assert "MSG: std_msgs/Header" in schemas["geometry_msgs/msg/WrenchStamped"]
        for topic, _schema, message in tools.read_mcap(path):
            recorded.setdefault(topic, []).append(message)

    by_topic = {}
    for item in sent:
        by_topic.setdefault(item["topic"], []).append(item)
    assert (
        set(recorded)
        == set(by_topic)
        == {
            f"/robot_{n}/{topic}"
            for n in (1, 2)
            for topic in ("ft_sensor/wrench", "tcp_pose", "teach/events")
        }
    )
    for topic, items in by_topic.items():
        messages = recorded[topic]
        assert [m.data for m in messages] == [bytes.fromhex(i["payload"]) for i in items], topic
        for item, message in zip(items, messages, strict=True):
            if item["attachment"]:  # rmw_zenoh: sequence and publish time from the attachment
                assert message.sequence == item["seq"]
                assert message.publish_time == item["ts"]
            else:  # the bridge layout has none: a per-channel counter and the receive time
                assert message.publish_time == message.log_time
        if not items[0]["attachment"]:
            assert [m.sequence for m in messages] == list(range(len(items)))
        assert all(m.log_time >= item["ts"] for m, item in zip(messages, items, strict=True))

    store = independent_typestore()
    with AnyReader(files, default_typestore=store) as reader:
        seen = 0
        for connection, _t, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            assert message.header.frame_id == "base"
            seen += 1
    assert seen == len(sent)

    catalog = Catalog(f"sqlite:///{data_dir / 'catalog.sqlite'}")
    logs = catalog.list()
    assert sorted(log.robot for log in logs) == ["robot_1", "robot_2"]
    for log in logs:
        path = Path(log.path)
        assert log.status == "closed"
        assert log.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
        assert log.size_bytes == path.stat().st_size
        assert log.message_counts == {
            f"/{log.robot}/ft_sensor/wrench": 400,
            f"/{log.robot}/tcp_pose": 400,
            f"/{log.robot}/teach/events": 2,
        }
        assert log.topics[f"/{log.robot}/teach/events"] == "cprim_msgs/msg/TeachEvent"
        assert log.start_ns <= log.end_ns
        events = catalog.teach_events(log.id)
        assert [(e.event, e.label) for e in events] == [("start", "funnel"), ("stop", "funnel")]
        stamps = [i["ts"] for i in by_topic[f"/{log.robot}/teach/events"]]
        assert [e.t_ns for e in events] == stamps  # the header stamps
    catalog.close()


def test_connect_mode_records_from_a_listening_peer_and_stops_on_sigint(tools, tmp_path):
    endpoint = f"tcp/127.0.0.1:{tools.free_port()}"
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("listen/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    data_dir = tmp_path / "data"
    status_every = {"CPRIM_STATUS_INTERVAL_S": "0.05"}  # its counters, in its log
    ingest = tools.ingest("--data-dir", str(data_dir), "--connect", endpoint, env=status_every)
    ingest.wait_ready()
    assert "listen -" in ingest.text()
    key = "7/robot_5/tcp_pose/geometry_msgs::msg::dds_::PoseStamped_/TypeHashNotSupported"
    publisher = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
    tools.wait_until(lambda: publisher.matching_status.matching)
    store = independent_typestore()
    types = store.types
    sent = []
    for seq in range(50):
        message = types["geometry_msgs/msg/PoseStamped"](
            header=types["std_msgs/msg/Header"](
                stamp=types["builtin_interfaces/msg/Time"](sec=seq, nanosec=0), frame_id="base"
            ),
            pose=types["geometry_msgs/msg/Pose"](
                position=types["geometry_msgs/msg/Point"](x=float(seq), y=0.0, z=0.0),
                orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            ),
        )
        data = bytes(store.serialize_cdr(message, "geometry_msgs/msg/PoseStamped"))
        stamp = time.time_ns()
        attachment = z_serialize((Int64(seq), Int64(stamp), [UInt8(0)] * 16)).to_bytes()
        publisher.put(data, attachment=attachment)
        sent.append((seq, stamp, data))
    received = re.compile(r"robot_5 \d+ msg/s \(50\)")  # the status line: 50 in
    tools.wait_until(lambda: received.search(ingest.text()))
    assert ingest.stop(signal.SIGINT) == 0, ingest.text()
    session.close()
    (path,) = data_dir.glob("robot_5/*.mcap")
    assert tools.doctor(path).returncode == 0
    got = [(m.sequence, m.publish_time, m.data) for _t, _s, m in tools.read_mcap(path)]
    assert got == sent
    assert "ingest: stopped; 50 messages recorded" in ingest.text()
