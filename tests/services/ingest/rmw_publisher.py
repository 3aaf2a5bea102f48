"""A stand-in ROS 2 robot on rmw_zenoh, run as its own process by the ingest tests.

It serialises with rosbags' own typestore (not the project's code) and attaches what
rmw_zenoh attaches, written with Zenoh's own serializer (``zenoh.ext``): int64 sequence
number, int64 source timestamp, the 16-byte GID as a sequence of uint8. Usage::

    python rmw_publisher.py SPEC.json

SPEC: ``connect`` (endpoint), ``robots`` (namespaces), ``count`` (wrench and pose messages
per robot; 0 = until ``duration_s``), ``rate_hz`` (per stream), ``out`` (a JSON-lines file
of every message published: key, topic, seq, ts, payload hex), ``bridge_robot`` (a robot
that publishes its wrench on the bridge layout, without attachment), ``teach`` (publish a
start and a stop event around the messages), ``wait_subscribers`` (the streams,
``robot/topic``, that have a subscriber to wait for before publishing: by default every
stream; it exits 1 if one has none within two minutes), ``stop_file`` (publish until this
file exists, checked every ten messages per stream, then stop as at ``count``).

Once everything is published it prints ``published`` and stays connected until its stdin
ends: a session closed at once could drop what it has not sent yet, and the test knows when
the ingest has it all (it watches the ingest), the publisher does not.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from pathlib import Path

import zenoh
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from zenoh.ext import Int64, UInt8, z_serialize

ROOT = Path(__file__).resolve().parents[3]
HASH = "RIHS01_" + "ab" * 32
TYPES = {
    "ft_sensor/wrench": (
        "geometry_msgs/msg/WrenchStamped",
        "geometry_msgs::msg::dds_::WrenchStamped_",
    ),
    "tcp_pose": ("geometry_msgs/msg/PoseStamped", "geometry_msgs::msg::dds_::PoseStamped_"),
    "teach/events": ("cprim_msgs/msg/TeachEvent", "cprim_msgs::msg::dds_::TeachEvent_"),
}


def typestore():
    store = get_typestore(Stores.ROS2_HUMBLE)
    text = (ROOT / "schemas" / "msg" / "TeachEvent.msg").read_text()
    store.register(get_types_from_msg(text, "cprim_msgs/msg/TeachEvent"))
    return store


def make_message(store, topic: str, seq: int, t_ns: int, *, event: str = "", label: str = ""):
    types = store.types
    stamp = types["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="base")
    vector3 = types["geometry_msgs/msg/Vector3"]
    if topic == "ft_sensor/wrench":
        wrench = types["geometry_msgs/msg/Wrench"](
            force=vector3(float(seq), 1.0, -2.0), torque=vector3(0.0, 0.0, 0.5)
        )
        return types["geometry_msgs/msg/WrenchStamped"](header=header, wrench=wrench)
    if topic == "tcp_pose":
        pose = types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=0.001 * seq, y=0.0, z=0.1),
            orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        )
        return types["geometry_msgs/msg/PoseStamped"](header=header, pose=pose)
    return types["cprim_msgs/msg/TeachEvent"](header=header, event=event, label=label)


def attachment(seq: int, t_ns: int, gid: bytes) -> bytes:
    return z_serialize((Int64(seq), Int64(t_ns), [UInt8(b) for b in gid])).to_bytes()


def open_session(endpoint: str) -> zenoh.Session:
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("listen/endpoints", "[]")
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(config)


class Robot:
    def __init__(self, session, store, robot: str, *, bridge: bool):
        self.robot, self.store, self.bridge = robot, store, bridge
        self.gid = hashlib.sha256(robot.encode()).digest()[:16]
        self.publishers = {}
        self.seq = dict.fromkeys(TYPES, 0)
        for topic, (_ros, dds) in TYPES.items():
            plain = bridge and topic == "ft_sensor/wrench"
            key = f"{robot}/{topic}" if plain else f"0/{robot}/{topic}/{dds}/{HASH}"
            self.publishers[topic] = (
                key,
                session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK),
            )

    def publish(self, topic: str, out, **fields) -> None:
        key, publisher = self.publishers[topic]
        seq = self.seq[topic]
        self.seq[topic] += 1
        t_ns = time.time_ns()
        data = bytes(
            self.store.serialize_cdr(
                make_message(self.store, topic, seq, t_ns, **fields), TYPES[topic][0]
            )
        )
        plain = self.bridge and topic == "ft_sensor/wrench"
        if plain:
            publisher.put(data)
        else:
            publisher.put(data, attachment=attachment(seq, t_ns, self.gid))
        out.write(
            json.dumps(
                {
                    "key": key,
                    "topic": f"/{self.robot}/{topic}",
                    "seq": seq,
                    "ts": t_ns,
                    "attachment": not plain,
                    "payload": data.hex(),
                }
            )
            + "\n"
        )


def wait_for_subscribers(robots: list[Robot], streams: list[str], timeout_s: float = 120) -> None:
    """Until each stream (``robot/topic``) has a subscriber; exit 1 after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    for robot in robots:
        for topic, (_key, publisher) in robot.publishers.items():
            if f"{robot.robot}/{topic}" not in streams:
                continue
            while not publisher.matching_status.matching:
                if time.monotonic() > deadline:
                    sys.exit(f"no subscriber of {robot.robot}/{topic} in {timeout_s} s")
                time.sleep(0.01)  # polls the matching status


def main() -> None:
    spec = json.loads(Path(sys.argv[1]).read_text())
    store = typestore()
    session = open_session(spec["connect"])
    robots = [
        Robot(session, store, name, bridge=name == spec.get("bridge_robot"))
        for name in spec["robots"]
    ]
    every = [f"{robot.robot}/{topic}" for robot in robots for topic in robot.publishers]
    wait_for_subscribers(robots, spec.get("wait_subscribers", every))
    count, rate = spec.get("count", 100), spec.get("rate_hz", 1000)
    end = time.monotonic() + spec.get("duration_s", 1e9)
    stop_file = Path(spec["stop_file"]) if "stop_file" in spec else None
    with Path(spec["out"]).open("w") as out:
        if spec.get("teach", True):
            for robot in robots:
                robot.publish("teach/events", out, event="start", label="funnel")
        start, n = time.monotonic(), 0
        while (count == 0 or n < count) and time.monotonic() < end:
            for robot in robots:
                robot.publish("ft_sensor/wrench", out)
                robot.publish("tcp_pose", out)
            n += 1
            if n % 10 == 0:
                out.flush()
                if stop_file is not None and stop_file.exists():
                    break
                lag = start + n / rate - time.monotonic()
                if lag > 0:
                    time.sleep(lag)
        if spec.get("teach", True):
            for robot in robots:
                robot.publish("teach/events", out, event="stop", label="funnel")
    print("published", flush=True)
    sys.stdin.read()
    session.close()


if __name__ == "__main__":
    main()
