"""The tool pose from a ROS 2 MCAP file's TF channels (``--pose-from-tf``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.writer import IndexType, Writer

from cprim.pipeline.errors import MissingChannelError
from cprim.pipeline.logs import read_recording, ros2
from cprim.pipeline.logs.tf import parse_frame_pair

T0_NS = 1_700_000_000_000_000_000
N = 50


def _transform(t_ns: int, parent: str, child: str, xyz, xyzw):
    types = ros2.typestore().types
    sec, nanosec = ros2.split_stamp_ns(t_ns)
    return types["geometry_msgs/msg/TransformStamped"](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=parent
        ),
        child_frame_id=child,
        transform=types["geometry_msgs/msg/Transform"](
            translation=types["geometry_msgs/msg/Vector3"](*map(float, xyz)),
            rotation=types["geometry_msgs/msg/Quaternion"](*map(float, xyzw)),
        ),
    )


def write_tf_mcap(path: Path) -> Path:
    """Wrench on /ft; TF: world -> base (static), base -> tool (moving along x, turning)."""
    store = ros2.typestore()
    with path.open("wb") as stream:
        writer = Writer(stream, index_types=IndexType.CHUNK | IndexType.MESSAGE)
        writer.start(profile="ros2")
        channels = {}
        for topic, msgtype in (
            ("/tf", ros2.TF_MESSAGE),
            ("/tf_static", ros2.TF_MESSAGE),
            ("/ft", ros2.WRENCH_STAMPED),
        ):
            schema = writer.register_schema(msgtype, "ros2msg", ros2.msgdef(msgtype).encode())
            channels[topic] = writer.register_channel(topic, "cdr", schema)

        def tf(topic: str, t_ns: int, *transforms) -> None:
            message = store.types[ros2.TF_MESSAGE](transforms=list(transforms))
            data = bytes(store.serialize_cdr(message, ros2.TF_MESSAGE))
            writer.add_message(channels[topic], t_ns, data, t_ns)

        tf("/tf_static", T0_NS, _transform(T0_NS, "world", "base", (1, 0, 0), (0, 0, 0, 1)))
        for k in range(N):
            t_ns = T0_NS + k * 10_000_000
            half = 0.5 * 0.01 * k  # the tool turns 0.01 rad per sample about z
            turn = (0, 0, np.sin(half), np.cos(half))
            tf("/tf", t_ns, _transform(t_ns, "base", "tool", (0.001 * k, 0, 0.2), turn))
            wrench = ros2.serialize_wrench_stamped(t_ns, "tool", [0, 0, -1.0], [0, 0, 0])
            writer.add_message(channels["/ft"], t_ns, wrench, t_ns)
        writer.finish()
    return path


def test_the_pose_is_the_chain_between_the_two_frames(tmp_path: Path) -> None:
    path = write_tf_mcap(tmp_path / "tf.mcap")
    with pytest.raises(MissingChannelError, match=r"--pose-from-tf BASE:TOOL takes the pose"):
        read_recording(path)
    demo = read_recording(path, pose_from_tf=("world", "tool")).demonstration
    assert demo.frame_id == "world"
    k = np.arange(N)
    np.testing.assert_allclose(demo.position_m[:, 0], 1.0 + 0.001 * k, atol=1e-12)
    np.testing.assert_allclose(demo.position_m[:, 2], 0.2, atol=1e-12)
    np.testing.assert_allclose(demo.orientation_xyzw[:, 2], np.sin(0.005 * k), atol=1e-12)
    # Walked against the link's direction, the transform is inverted: tool -> world.
    back = read_recording(path, pose_from_tf=("tool", "world")).demonstration
    np.testing.assert_allclose(back.position_m[0], [-1.0, 0.0, -0.2], atol=1e-12)


def test_bad_frame_pairs(tmp_path: Path) -> None:
    path = write_tf_mcap(tmp_path / "tf.mcap")
    with pytest.raises(MissingChannelError, match=r"every link between them is static"):
        read_recording(path, pose_from_tf=("world", "base"))
    for text, reason in (("base", "is not BASE:TOOL"), ("a:a", "the same frame twice")):
        with pytest.raises(ValueError, match=reason):
            parse_frame_pair(text)
    assert parse_frame_pair("/base_link:tool0") == ("base_link", "tool0")
