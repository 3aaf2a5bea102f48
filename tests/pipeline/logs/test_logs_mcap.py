"""MCAP writing and reading: round trip, independent readers, channels, damage."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Metadata
from mcap.stream_reader import StreamReader
from mcap.writer import IndexType, Writer
from rosbags.highlevel import AnyReader

from cprim.pipeline.errors import (
    CorruptLogError,
    InvalidDemonstrationError,
    LogReadError,
    MissingChannelError,
)
from cprim.pipeline.logs import read_demonstration, ros2, write_demonstration_mcap
from cprim.schemas import Demonstration

T0_NS = 1_700_000_000_000_000_000
STEP_NS = 10_000_000  # 100 Hz


def make_demo(n: int = 300, *, frame_id: str = "base", full: bool = True) -> Demonstration:
    rng = np.random.default_rng(7)
    t_ns = T0_NS + np.arange(n, dtype=np.int64) * STEP_NS
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return Demonstration(
        frame_id=frame_id,
        pose_t_ns=t_ns,
        position_m=rng.uniform(-1, 1, size=(n, 3)),
        orientation_xyzw=quat if full else None,
        wrench_t_ns=t_ns + 3_000_000,  # distinct from every pose stamp
        force_n=rng.normal(0, 10, size=(n, 3)),
        torque_nm=rng.normal(0, 1, size=(n, 3)) if full else None,
    )


def write_raw(path: Path, channels: dict[str, str], messages: list[tuple[str, int, bytes]]) -> Path:
    """Write an MCAP with the given ``topic: type`` channels and (topic, log_time, data)."""
    with path.open("wb") as stream:
        writer = Writer(stream, index_types=IndexType.CHUNK | IndexType.MESSAGE)
        writer.start(profile="ros2")
        ids = {}
        schema_ids: dict[str, int] = {}
        for topic, msgtype in channels.items():
            if msgtype not in schema_ids:
                schema_ids[msgtype] = writer.register_schema(
                    msgtype, "ros2msg", ros2.msgdef(msgtype).encode()
                )
            ids[topic] = writer.register_channel(topic, "cdr", schema_ids[msgtype])
        for topic, log_time, data in messages:
            writer.add_message(ids[topic], log_time, data, log_time)
        writer.finish()
    return path


def wrench_messages(
    topic: str, t_ns: np.ndarray, force_n: np.ndarray, frame: str = "base"
) -> list[tuple[str, int, bytes]]:
    zeros = np.zeros(3)
    return [
        (topic, int(t), ros2.serialize_wrench_stamped(int(t), frame, f, zeros))
        for t, f in zip(t_ns, force_n, strict=True)
    ]


def pose_messages(
    topic: str, t_ns: np.ndarray, position_m: np.ndarray, frame: str = "base"
) -> list[tuple[str, int, bytes]]:
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    return [
        (topic, int(t), ros2.serialize_pose_stamped(int(t), frame, p, identity))
        for t, p in zip(t_ns, position_m, strict=True)
    ]


# --- round trip ------------------------------------------------------------------------------


def test_round_trip_keeps_times_values_and_frame(tmp_path: Path) -> None:
    demo = make_demo(frame_id="workcell")
    path = write_demonstration_mcap(tmp_path / "run1.mcap", demo)
    loaded = read_demonstration(path)
    back = loaded.demonstration
    assert loaded.warnings == ()
    assert back.source == str(path)
    assert back.frame_id == "workcell"
    assert back.pose_t_ns.dtype == np.int64
    np.testing.assert_array_equal(back.pose_t_ns, demo.pose_t_ns)
    np.testing.assert_array_equal(back.wrench_t_ns, demo.wrench_t_ns)
    np.testing.assert_allclose(back.position_m, demo.position_m)
    np.testing.assert_allclose(back.orientation_xyzw, demo.orientation_xyzw)
    np.testing.assert_allclose(back.force_n, demo.force_n)
    np.testing.assert_allclose(back.torque_nm, demo.torque_nm)


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_missing_orientation_and_torque_read_back_as_identity_and_zeros(
    tmp_path: Path, compression: str
) -> None:
    demo = make_demo(full=False)
    path = write_demonstration_mcap(tmp_path / "bare.mcap", demo, compression=compression)
    back = read_demonstration(path).demonstration
    np.testing.assert_array_equal(back.orientation_xyzw, np.tile([0.0, 0.0, 0.0, 1.0], (300, 1)))
    np.testing.assert_array_equal(back.torque_nm, np.zeros((300, 3)))
    np.testing.assert_allclose(back.force_n, demo.force_n)


def test_file_reads_with_make_reader_and_rosbags_deserialise(tmp_path: Path) -> None:
    demo = make_demo()
    path = write_demonstration_mcap(
        tmp_path / "run1.mcap", demo, wrench_topic="/r/wrench", pose_topic="/r/pose", robot="r7"
    )
    with path.open("rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None
        assert {s.name: s.encoding for s in summary.schemas.values()} == {
            ros2.WRENCH_STAMPED: "ros2msg",
            ros2.POSE_STAMPED: "ros2msg",
        }
        for schema in summary.schemas.values():
            assert schema.data.decode() == ros2.msgdef(schema.name)
        by_topic = {c.topic: c for c in summary.channels.values()}
        assert set(by_topic) == {"/r/wrench", "/r/pose"}
        for channel in by_topic.values():
            assert channel.message_encoding == "cdr"
            assert channel.metadata == {"offered_qos_profiles": ""}
        assert summary.chunk_indexes
        # The metadata record is indexed, so a seeking reader finds it.
        metadata = list(reader.iter_metadata())
        assert [m.name for m in metadata] == ["cprim"]
        assert metadata[0].metadata["recorder"] == "compliant-primitives"
        stamps: dict[str, list[int]] = {"/r/wrench": [], "/r/pose": []}
        sequences: dict[str, list[int]] = {"/r/wrench": [], "/r/pose": []}
        log_times = []
        forces = []
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            decoded = ros2.typestore().deserialize_cdr(message.data, schema.name)
            stamp = decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec
            assert stamp == message.log_time == message.publish_time
            assert decoded.header.frame_id == "base"
            stamps[channel.topic].append(stamp)
            sequences[channel.topic].append(message.sequence)
            log_times.append(message.log_time)
            if channel.topic == "/r/wrench":
                force = decoded.wrench.force
                forces.append((force.x, force.y, force.z))
    assert log_times == sorted(log_times)
    with path.open("rb") as stream:
        records = StreamReader(stream, validate_crcs=True).records
        metadata = [(r.name, r.metadata) for r in records if isinstance(r, Metadata)]
    assert metadata == [("cprim", {"robot": "r7", "recorder": "compliant-primitives"})]
    assert stamps["/r/pose"] == demo.pose_t_ns.tolist()
    assert stamps["/r/wrench"] == demo.wrench_t_ns.tolist()
    assert sequences["/r/pose"] == list(range(300))
    assert sequences["/r/wrench"] == list(range(300))
    np.testing.assert_allclose(forces, demo.force_n)


def test_file_reads_with_rosbags_anyreader(tmp_path: Path) -> None:
    demo = make_demo()
    path = write_demonstration_mcap(tmp_path / "run1.mcap", demo)
    positions = []
    torques = []
    with AnyReader([path]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert topics == {"/ft_sensor/wrench": ros2.WRENCH_STAMPED, "/tcp_pose": ros2.POSE_STAMPED}
        for connection, timestamp, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            if connection.topic == "/tcp_pose":
                p = message.pose.position
                positions.append((p.x, p.y, p.z))
                assert timestamp == message.header.stamp.sec * 10**9 + message.header.stamp.nanosec
            else:
                t = message.wrench.torque
                torques.append((t.x, t.y, t.z))
    np.testing.assert_allclose(positions, demo.position_m)
    np.testing.assert_allclose(torques, demo.torque_nm)


# --- channels ----------------------------------------------------------------------------------


def two_wrench_file(tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray]:
    t_ns = T0_NS + np.arange(50, dtype=np.int64) * STEP_NS
    force_a = np.full((50, 3), 1.0)
    force_b = np.full((50, 3), 2.0)
    messages = (
        pose_messages("/tcp_pose", t_ns, np.zeros((50, 3)))
        + wrench_messages("/ft_a/wrench", t_ns + 1, force_a)
        + wrench_messages("/ft_b/wrench", t_ns + 2, force_b)
    )
    channels = {
        "/tcp_pose": ros2.POSE_STAMPED,
        "/ft_a/wrench": ros2.WRENCH_STAMPED,
        "/ft_b/wrench": ros2.WRENCH_STAMPED,
    }
    return write_raw(tmp_path / "two.mcap", channels, messages), force_a, force_b


def test_two_wrench_channels_need_a_topic(tmp_path: Path) -> None:
    path, _, force_b = two_wrench_file(tmp_path)
    with pytest.raises(MissingChannelError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert "two.mcap" in message
    assert "/ft_a/wrench" in message
    assert "/ft_b/wrench" in message
    assert "--wrench-topic" in message
    chosen = read_demonstration(path, wrench_topic="/ft_b/wrench").demonstration
    np.testing.assert_array_equal(chosen.force_n, force_b)


def test_unknown_topic_is_named_with_what_the_file_has(tmp_path: Path) -> None:
    path, _, _ = two_wrench_file(tmp_path)
    with pytest.raises(MissingChannelError) as caught:
        read_demonstration(path, wrench_topic="/nope", pose_topic="/tcp_pose")
    message = str(caught.value)
    assert "two.mcap" in message
    assert "/nope" in message
    assert "/ft_a/wrench: geometry_msgs/msg/WrenchStamped" in message


def test_topic_of_the_wrong_type_is_rejected(tmp_path: Path) -> None:
    path, _, _ = two_wrench_file(tmp_path)
    with pytest.raises(MissingChannelError) as caught:
        read_demonstration(path, wrench_topic="/tcp_pose")
    message = str(caught.value)
    assert "two.mcap" in message
    assert "'/tcp_pose' is not geometry_msgs/msg/WrenchStamped" in message


def test_missing_pose_channel_names_the_type_and_the_channels(tmp_path: Path) -> None:
    t_ns = T0_NS + np.arange(10, dtype=np.int64) * STEP_NS
    path = write_raw(
        tmp_path / "nopose.mcap",
        {"/ft/wrench": ros2.WRENCH_STAMPED},
        wrench_messages("/ft/wrench", t_ns, np.zeros((10, 3))),
    )
    with pytest.raises(MissingChannelError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert "nopose.mcap" in message
    assert f"no {ros2.POSE_STAMPED} channel" in message
    assert "/ft/wrench: geometry_msgs/msg/WrenchStamped" in message


# --- stamps and frames -------------------------------------------------------------------------


def test_non_increasing_header_stamp_names_topic_and_sample(tmp_path: Path) -> None:
    t_ns = T0_NS + np.arange(40, dtype=np.int64) * STEP_NS
    pose_t_ns = t_ns.copy()
    pose_t_ns[17] = pose_t_ns[16]
    channels = {"/r/tcp_pose": ros2.POSE_STAMPED, "/r/wrench": ros2.WRENCH_STAMPED}
    messages = pose_messages("/r/tcp_pose", pose_t_ns, np.zeros((40, 3))) + wrench_messages(
        "/r/wrench", t_ns, np.zeros((40, 3))
    )
    path = write_raw(tmp_path / "stamps.mcap", channels, messages)
    with pytest.raises(InvalidDemonstrationError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: topic /r/tcp_pose: pose_t_ns: timestamps must increase")
    assert "sample 17" in message


def test_zero_stamps_fall_back_to_log_time_and_frames_may_differ(tmp_path: Path) -> None:
    t_ns = T0_NS + np.arange(20, dtype=np.int64) * STEP_NS
    zeros = np.zeros(3)
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    pose = [
        ("/tcp_pose", int(t), ros2.serialize_pose_stamped(0, "", zeros, identity)) for t in t_ns
    ]
    channels = {"/tcp_pose": ros2.POSE_STAMPED, "/ft": ros2.WRENCH_STAMPED}
    path = write_raw(
        tmp_path / "zero.mcap",
        channels,
        pose + wrench_messages("/ft", t_ns, np.ones((20, 3)), "ft"),
    )
    loaded = read_demonstration(path)
    np.testing.assert_array_equal(loaded.demonstration.pose_t_ns, t_ns)
    assert loaded.demonstration.frame_id == "base"
    assert len(loaded.warnings) == 2
    assert "/tcp_pose: every header stamp is zero; using MCAP log times" in loaded.warnings[0]
    assert "forces are taken as given in the pose frame" in loaded.warnings[1]
    assert all("zero.mcap" in w for w in loaded.warnings)


# --- truncated files ---------------------------------------------------------------------------


def complete_chunk_end_ns(path: Path, cut: int) -> int:
    """The latest message time among chunks that lie wholly before byte ``cut``."""
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    ends = [
        c.message_end_time
        for c in summary.chunk_indexes
        if c.chunk_start_offset + c.chunk_length <= cut
    ]
    return max(ends, default=-1)


def cut_points(path: Path) -> list[int]:
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    size = path.stat().st_size
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    middle = chunks[len(chunks) // 2].chunk_start_offset
    last_end = chunks[-1].chunk_start_offset + chunks[-1].chunk_length
    return [
        int(size * 0.6),
        int(size * 0.9),
        middle,  # on a record boundary
        middle + 5,  # inside the record's 8-byte length: struct.error in mcap
        middle + 30,  # inside the chunk's fixed fields
        last_end + 20,  # every chunk complete, cut in the indexes and summary
        size - 3,  # inside the closing magic
    ]


@pytest.mark.parametrize("which", range(7))
def test_truncated_file_recovers_every_complete_chunk(tmp_path: Path, which: int) -> None:
    demo = make_demo()
    full = write_demonstration_mcap(tmp_path / "full.mcap", demo, chunk_size=4096)
    cut = cut_points(full)[which]
    path = tmp_path / "run1.mcap"
    path.write_bytes(full.read_bytes()[:cut])
    loaded = read_demonstration(path)
    back = loaded.demonstration
    end_ns = complete_chunk_end_ns(full, cut)
    expected_pose = demo.pose_t_ns[demo.pose_t_ns <= end_ns]
    expected_wrench = demo.wrench_t_ns[demo.wrench_t_ns <= end_ns]
    np.testing.assert_array_equal(back.pose_t_ns, expected_pose)
    np.testing.assert_array_equal(back.wrench_t_ns, expected_wrench)
    np.testing.assert_allclose(back.force_n, demo.force_n[: len(expected_wrench)])
    assert len(loaded.warnings) == 1
    assert loaded.warnings[0] == (
        f"{path}: file is truncated (no footer); recovered {len(expected_wrench)} wrench "
        f"and {len(expected_pose)} pose messages"
    )
    if which < 2:
        assert len(expected_pose) < len(demo.pose_t_ns)


def test_file_cut_before_any_message_is_missing_channels(tmp_path: Path) -> None:
    full = write_demonstration_mcap(tmp_path / "full.mcap", make_demo(), chunk_size=4096)
    path = tmp_path / "short.mcap"
    path.write_bytes(full.read_bytes()[:100])
    with pytest.raises(MissingChannelError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: no geometry_msgs/msg/WrenchStamped channel")
    assert "the file has no messages" in message
    assert "the file is truncated" in message


# --- corrupt files -----------------------------------------------------------------------------


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_flipped_bytes_inside_a_chunk_are_corrupt(tmp_path: Path, compression: str) -> None:
    full = write_demonstration_mcap(
        tmp_path / "full.mcap", make_demo(), chunk_size=4096, compression=compression
    )
    with full.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    chunk = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)[3]
    data = bytearray(full.read_bytes())
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle : middle + 4] = bytes(b ^ 0xFF for b in data[middle : middle + 4])
    path = tmp_path / "bad.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(CorruptLogError, match=r"bad\.mcap: corrupt MCAP") as caught:
        read_demonstration(path)
    assert caught.value.__cause__ is not None


def test_bad_record_length_in_a_complete_file_is_corrupt_not_truncated(tmp_path: Path) -> None:
    full = write_demonstration_mcap(tmp_path / "full.mcap", make_demo(), chunk_size=4096)
    with full.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    offset = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)[2].chunk_start_offset
    data = bytearray(full.read_bytes())
    data[offset + 1 : offset + 9] = (10**6).to_bytes(8, "little")  # longer than the file
    path = tmp_path / "len.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(CorruptLogError, match=r"len\.mcap: corrupt MCAP record"):
        read_demonstration(path)


@pytest.mark.parametrize("content", [b"t,px,py,pz\n1,2,3,4\n", b"", b"\x89MC"])
def test_non_mcap_file_is_not_an_mcap_file(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "notes.mcap"
    path.write_bytes(content)
    with pytest.raises(CorruptLogError, match=r"notes\.mcap: not an MCAP file"):
        read_demonstration(path)


def test_undecodable_payload_names_topic_and_message_index(tmp_path: Path) -> None:
    t_ns = T0_NS + np.arange(10, dtype=np.int64) * STEP_NS
    pose = pose_messages("/tcp_pose", t_ns, np.zeros((10, 3)))
    pose[5] = ("/tcp_pose", pose[5][1], pose[5][2][:30])
    channels = {"/tcp_pose": ros2.POSE_STAMPED, "/ft": ros2.WRENCH_STAMPED}
    path = write_raw(
        tmp_path / "cdr.mcap", channels, pose + wrench_messages("/ft", t_ns, np.zeros((10, 3)))
    )
    with pytest.raises(CorruptLogError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: topic /tcp_pose: message 5: not a valid")
    assert caught.value.__cause__ is not None


# --- dispatch ----------------------------------------------------------------------------------


def test_missing_file_and_unknown_suffix(tmp_path: Path) -> None:
    with pytest.raises(LogReadError, match=r"gone\.mcap: no such file"):
        read_demonstration(tmp_path / "gone.mcap")
    other = tmp_path / "run1.rec"
    other.write_bytes(b"x")
    with pytest.raises(LogReadError) as caught:
        read_demonstration(other)
    assert type(caught.value) is LogReadError
    assert "run1.rec" in str(caught.value)
    assert ".mcap, .bag, .csv" in str(caught.value)


def test_written_files_pass_mcap_doctor(tmp_path):
    # pymcap-cli's doctor: an independent check of records, indexes and summary.
    t = np.arange(200, dtype=np.int64) * 10_000_000
    demo = Demonstration(
        pose_t_ns=t,
        position_m=np.outer(np.arange(200) * 3e-4, [0, 0, -1.0]),
        wrench_t_ns=t,
        force_n=np.ones((200, 3)),
    )
    path = write_demonstration_mcap(tmp_path / "doctor.mcap", demo, chunk_size=2048)
    doctor = Path(sys.executable).parent / "pymcap-cli"
    result = subprocess.run(
        [str(doctor), "doctor", str(path)], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "passed" in result.stdout
