"""rosbag2 folders (written with rosbags' own Writer) and MCAP teach events, read back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.writer import IndexType, Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as BagWriter
from scipy.spatial.transform import Rotation

from cprim.pipeline.errors import CorruptLogError, LogReadError, MissingChannelError
from cprim.pipeline.logs import read_demonstration, read_recording, ros2, write_demonstration_mcap
from cprim.pipeline.segmentation import cut_demonstration, segment
from cprim.schemas import Demonstration
from cprim.schemas.segmentation import TeachEventKind
from cprim.schemas.tool import ToolModel

T0_NS = 1_700_000_000_000_000_000
N = 120


def make_demo() -> Demonstration:
    rng = np.random.default_rng(11)
    t_ns = T0_NS + np.arange(N, dtype=np.int64) * 10_000_000
    return Demonstration(
        frame_id="base",
        pose_t_ns=t_ns,
        position_m=np.cumsum(rng.normal(0, 0.001, (N, 3)), axis=0),
        orientation_xyzw=Rotation.random(N, random_state=3).as_quat(),
        wrench_t_ns=t_ns + 2_000_000,
        force_n=rng.normal(0, 5, (N, 3)),
        torque_nm=rng.normal(0, 0.5, (N, 3)),
    )


def teach_event(t_ns: int, event: str, label: str = "") -> bytes:
    types = ros2.typestore().types
    sec, nanosec = ros2.split_stamp_ns(t_ns)
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=""
    )
    message = types[ros2.TEACH_EVENT](header=header, event=event, label=label)
    return bytes(ros2.typestore().serialize_cdr(message, ros2.TEACH_EVENT))


EVENTS = [(T0_NS + 100_000_000, "start", "slide"), (T0_NS + 900_000_000, "stop", "")]


def write_bag(
    path: Path,
    demo: Demonstration,
    *,
    storage: StoragePlugin = StoragePlugin.MCAP,
    events: list[tuple[int, str, str]] = EVENTS,
    extra_pose_topic: str | None = None,
    with_wrench: bool = True,
) -> Path:
    store = ros2.typestore()
    with BagWriter(path, version=9, storage_plugin=storage) as writer:
        pose = writer.add_connection("/tcp_pose", ros2.POSE_STAMPED, typestore=store)
        wrench = (
            writer.add_connection("/ft_sensor/wrench", ros2.WRENCH_STAMPED, typestore=store)
            if with_wrench
            else None
        )
        teach = writer.add_connection("/teach/events", ros2.TEACH_EVENT, typestore=store)
        other = (
            writer.add_connection(extra_pose_topic, ros2.POSE_STAMPED, typestore=store)
            if extra_pose_topic
            else None
        )
        for k in range(N):
            t_pose, t_wrench = int(demo.pose_t_ns[k]), int(demo.wrench_t_ns[k])
            data = ros2.serialize_pose_stamped(
                t_pose, demo.frame_id, demo.position_m[k], demo.orientation_xyzw[k]
            )
            writer.write(pose, t_pose, data)
            if other is not None:
                writer.write(other, t_pose, data)
            if wrench is not None:
                writer.write(
                    wrench,
                    t_wrench,
                    ros2.serialize_wrench_stamped(
                        t_wrench, "ft_sensor", demo.force_n[k], demo.torque_nm[k]
                    ),
                )
        for t_ns, event, label in events:
            writer.write(teach, t_ns, teach_event(t_ns, event, label))
    return path


@pytest.mark.parametrize(
    "storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3], ids=["mcap", "sqlite3"]
)
def test_bag_round_trip_with_teach_events(tmp_path: Path, storage: StoragePlugin) -> None:
    demo = make_demo()
    bag = write_bag(tmp_path / "bag", demo, storage=storage)
    loaded = read_demonstration(bag)
    back = loaded.demonstration
    assert back.source == str(bag)
    assert back.frame_id == "base"
    np.testing.assert_array_equal(back.pose_t_ns, demo.pose_t_ns)
    np.testing.assert_array_equal(back.wrench_t_ns, demo.wrench_t_ns)
    np.testing.assert_array_equal(back.position_m, demo.position_m)
    np.testing.assert_array_equal(back.force_n, demo.force_n)
    np.testing.assert_array_equal(back.torque_nm, demo.torque_nm)
    np.testing.assert_allclose(back.orientation_xyzw, demo.orientation_xyzw, atol=1e-15)
    assert any("wrench frame 'ft_sensor' differs from pose frame" in w for w in loaded.warnings)

    recording = read_recording(bag)
    assert [(e.t_ns, e.event, e.label) for e in recording.events] == [
        (T0_NS + 100_000_000, TeachEventKind.START, "slide"),
        (T0_NS + 900_000_000, TeachEventKind.STOP, ""),
    ]
    (only,) = segment(recording.demonstration, recording.events)
    assert (only.start_ns, only.end_ns, only.label) == (EVENTS[0][0], EVENTS[1][0], "slide")
    assert len(cut_demonstration(recording.demonstration, only).pose_t_ns) == 81


def test_bag_with_a_tool_is_compensated(tmp_path: Path) -> None:
    demo = make_demo()
    tool = ToolModel(mass_kg=1.0, force_bias_n=(0.0, 0.0, 1.0))
    bag = write_bag(tmp_path / "bag", demo)
    raw = read_demonstration(bag).demonstration
    compensated = read_demonstration(bag, tool=tool).demonstration
    np.testing.assert_array_equal(
        read_recording(bag, tool).demonstration.force_n, compensated.force_n
    )
    # Identity frames: contact = R (raw - bias - m g_sensor) = R (raw - bias) + (0, 0, 9.81)
    # in the base frame. The last wrench sample is after the last pose: orientation held.
    held = Rotation.from_quat(raw.orientation_xyzw[-1])
    expected_last = held.apply(np.array(raw.force_n[-1]) - [0.0, 0.0, 1.0]) + np.array(
        [0.0, 0.0, 9.81]
    )
    np.testing.assert_allclose(compensated.force_n[-1], expected_last, atol=1e-9)


def test_bag_channel_problems_name_the_topics(tmp_path: Path) -> None:
    demo = make_demo()
    two = write_bag(tmp_path / "two", demo, extra_pose_topic="/other_pose")
    with pytest.raises(MissingChannelError, match=r"several .*PoseStamped topics") as caught:
        read_demonstration(two)
    # The flag to pass, and every topic of the bag with its type, not only the ambiguous ones.
    assert "pass --pose-topic to choose one" in str(caught.value)
    assert str(caught.value).endswith(
        "the bag has /ft_sensor/wrench: geometry_msgs/msg/WrenchStamped, "
        "/other_pose: geometry_msgs/msg/PoseStamped, /tcp_pose: geometry_msgs/msg/PoseStamped, "
        "/teach/events: cprim_msgs/msg/TeachEvent"
    )
    assert len(read_demonstration(two, pose_topic="/other_pose").demonstration.pose_t_ns) == N
    with pytest.raises(MissingChannelError, match=r"--pose-topic /nope: no .*PoseStamped topic"):
        read_demonstration(two, pose_topic="/nope")
    no_wrench = write_bag(tmp_path / "no_wrench", demo, with_wrench=False)
    with pytest.raises(MissingChannelError, match=r"no geometry_msgs/msg/WrenchStamped topic"):
        read_demonstration(no_wrench)
    bad_event = write_bag(tmp_path / "bad_event", demo, events=[(T0_NS, "restart", "")])
    with pytest.raises(CorruptLogError, match=r"message 0: unknown teach event 'restart'"):
        read_recording(bad_event)
    assert read_demonstration(bad_event).demonstration.source == str(bad_event)


def test_folders_that_are_not_bags(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(LogReadError, match=r"empty: not a rosbag2 folder \(no metadata\.yaml\)"):
        read_demonstration(empty)
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "metadata.yaml").write_text("rosbag2_bagfile_information: [", encoding="utf-8")
    with pytest.raises(CorruptLogError, match=r"broken: not a readable rosbag2 folder"):
        read_recording(broken)


def test_mcap_teach_events_are_read_with_the_recording(tmp_path: Path) -> None:
    demo = make_demo()
    plain = write_demonstration_mcap(tmp_path / "plain.mcap", demo)
    assert read_recording(plain).events == ()
    path = tmp_path / "teach.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream, index_types=IndexType.CHUNK | IndexType.MESSAGE)
        writer.start(profile="ros2")
        ids = {}
        for topic, msgtype in (
            ("/tcp_pose", ros2.POSE_STAMPED),
            ("/ft_sensor/wrench", ros2.WRENCH_STAMPED),
            ("/teach/events", ros2.TEACH_EVENT),
        ):
            schema = writer.register_schema(msgtype, "ros2msg", ros2.msgdef(msgtype).encode())
            ids[msgtype] = writer.register_channel(topic, "cdr", schema)
        for k in range(N):
            t_pose, t_wrench = int(demo.pose_t_ns[k]), int(demo.wrench_t_ns[k])
            writer.add_message(
                ids[ros2.POSE_STAMPED],
                t_pose,
                ros2.serialize_pose_stamped(
                    t_pose, "base", demo.position_m[k], demo.orientation_xyzw[k]
                ),
                t_pose,
            )
            writer.add_message(
                ids[ros2.WRENCH_STAMPED],
                t_wrench,
                ros2.serialize_wrench_stamped(t_wrench, "base", demo.force_n[k], demo.torque_nm[k]),
                t_wrench,
            )
        for t_ns, event, label in [*EVENTS, (T0_NS + 950_000_000, "discard", "")]:
            writer.add_message(ids[ros2.TEACH_EVENT], t_ns, teach_event(t_ns, event, label), t_ns)
        writer.finish()
    recording = read_recording(path)
    assert [e.event for e in recording.events] == ["start", "stop", "discard"]
    assert segment(recording.demonstration, recording.events) == []  # the stop was discarded
