"""ROS 1 bags (written with rosbags' own ROS 1 Writer) read directly, within the decode limits."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ros1_bags import QUARTER_TURN_Z, T0_NS, TOOL_OFFSET_M, position, write_ros1_bag

from cprim.pipeline.errors import CorruptLogError, LogTooLargeError, MissingChannelError
from cprim.pipeline.logs import DecodeLimits, read_demonstration, read_recording
from cprim.pipeline.logs.bag_limits import check_rosbag1

N = 200


@pytest.mark.parametrize("compression", [None, "bz2", "lz4"])
def test_a_ros1_bag_reads_like_a_rosbag2_one(tmp_path: Path, compression: str | None) -> None:
    bag = write_ros1_bag(tmp_path / "run.bag", n=N, compression=compression)
    recording = read_recording(bag)
    demo = recording.demonstration
    assert demo.source == str(bag)
    assert demo.frame_id == "base"
    np.testing.assert_array_equal(demo.pose_t_ns, T0_NS + np.arange(N) * 10_000_000)
    np.testing.assert_allclose(demo.position_m, [position(k) for k in range(N)])
    np.testing.assert_allclose(demo.orientation_xyzw, np.tile(QUARTER_TURN_Z, (N, 1)))
    np.testing.assert_allclose(demo.force_n[:, 2], -2.0 - 0.01 * np.arange(N))
    # The raw sensor frame is kept beside the demonstration, not rewritten to the base.
    assert recording.wrench_frame_id == "link_ft"
    assert any(
        "wrench frame 'link_ft' differs from pose frame 'base'" in w for w in recording.warnings
    )
    assert read_demonstration(bag).demonstration.pose_t_ns.size == N


def test_two_wrench_topics_are_named_with_every_topic(tmp_path: Path) -> None:
    bag = write_ros1_bag(tmp_path / "two.bag", wrench_topics=("/ft_a", "/ft_b"))
    with pytest.raises(MissingChannelError) as caught:
        read_recording(bag)
    message = str(caught.value)
    assert "several geometry_msgs/msg/WrenchStamped topics (/ft_a, /ft_b)" in message
    assert "pass --wrench-topic to choose one" in message
    assert message.endswith(
        "the bag has /ft_a: geometry_msgs/msg/WrenchStamped, "
        "/ft_b: geometry_msgs/msg/WrenchStamped, /tcp_pose: geometry_msgs/msg/PoseStamped"
    )
    chosen = read_recording(bag, wrench_topic="/ft_b").demonstration
    np.testing.assert_allclose(chosen.force_n[:, 0], 2.0)  # the second topic's x force


def test_the_pose_comes_from_tf_through_a_static_link(tmp_path: Path) -> None:
    bag = write_ros1_bag(tmp_path / "tf.bag", with_pose=False, with_tf=True)
    with pytest.raises(MissingChannelError, match=r"--pose-from-tf BASE:TOOL takes the pose"):
        read_recording(bag)
    demo = read_recording(bag, pose_from_tf=("base_link", "tool0")).demonstration
    assert demo.frame_id == "base_link"
    # tool0 is 0.1 m along link_1's x, and link_1 is turned 90 degrees about z: +y in the base.
    offset = np.array([0.0, TOOL_OFFSET_M[0], 0.0])
    np.testing.assert_allclose(
        demo.position_m, [position(k) + offset for k in range(N)], atol=1e-12
    )
    np.testing.assert_allclose(demo.orientation_xyzw, np.tile(QUARTER_TURN_Z, (N, 1)), atol=1e-12)
    with pytest.raises(
        MissingChannelError, match=r"no frame 'flange' in TF; frames: base_link, link_1, tool0"
    ):
        read_recording(bag, pose_from_tf=("base_link", "flange"))


def test_a_chunk_over_the_limits_is_refused_before_rosbags_reads_it(tmp_path: Path) -> None:
    bag = write_ros1_bag(tmp_path / "run.bag", compression="bz2")
    with pytest.raises(
        LogTooLargeError,
        match=r"a chunk declares \d+ bytes uncompressed, more than the limit of 4096 bytes",
    ):
        read_recording(bag, limits=DecodeLimits(max_chunk_bytes=4096))
    with pytest.raises(LogTooLargeError, match=r"more than the limit of 20000 bytes per bag"):
        check_rosbag1(bag, DecodeLimits(max_total_bytes=20_000))
    check_rosbag1(bag)  # within the default limits


def test_a_chunk_that_expands_past_its_declared_size_is_corrupt(tmp_path: Path) -> None:
    bag = write_ros1_bag(tmp_path / "lying.bag", compression="bz2")
    data = bytearray(bag.read_bytes())
    at = data.index(b"size=") + len(b"size=")
    declared = int.from_bytes(data[at : at + 4], "little")
    data[at : at + 4] = (declared // 10).to_bytes(4, "little")  # claims a tenth of its size
    bag.write_bytes(bytes(data))
    with pytest.raises(
        CorruptLogError, match=rf"does not decompress to the {declared // 10} bytes"
    ):
        read_recording(bag)


def test_not_a_bag_and_a_cut_bag(tmp_path: Path) -> None:
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"#ROSBAG V1.2\n...")
    with pytest.raises(CorruptLogError, match=r"junk\.bag: not a ROS 1 bag of format 2\.0"):
        read_recording(junk)
    bag = write_ros1_bag(tmp_path / "cut.bag")
    bag.write_bytes(bag.read_bytes()[:3000])
    with pytest.raises(CorruptLogError, match=r"cut\.bag: the file is cut short in a record"):
        read_recording(bag)
