"""Key expressions in the rmw_zenoh and zenoh-bridge-ros2dds layouts."""

from __future__ import annotations

import pytest

from cprim.services.ingest.errors import BadKeyError
from cprim.services.ingest.keys import (
    DEFAULT_TOPIC_TYPES,
    KeyParser,
    TopicKey,
    dds_type_name,
    rmw_zenoh_key,
    ros_type_from_dds,
)

HASH = "RIHS01_" + "0f" * 32
PARSER = KeyParser({**DEFAULT_TOPIC_TYPES, "arm/joint_states": "sensor_msgs/msg/JointState"})


@pytest.mark.parametrize(
    ("key", "expected"),
    [
        (
            f"0/robot_7/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/{HASH}",
            TopicKey(
                "robot_7",
                "ft_sensor/wrench",
                "geometry_msgs/msg/WrenchStamped",
                HASH,
                0,
                "rmw_zenoh",
            ),
        ),
        (
            "42/fleet/robot_7/tcp_pose/geometry_msgs::msg::dds_::PoseStamped_/TypeHashNotSupported",
            TopicKey(
                "fleet/robot_7",
                "tcp_pose",
                "geometry_msgs/msg/PoseStamped",
                "TypeHashNotSupported",
                42,
                "rmw_zenoh",
            ),
        ),
        (
            "0/robot_7/teach/events/cprim_msgs::msg::dds_::TeachEvent_",
            TopicKey("robot_7", "teach/events", "cprim_msgs/msg/TeachEvent", "", 0, "rmw_zenoh"),
        ),
        (
            "0/robot_7/imu/sensor_msgs::msg::Imu/RIHS01_x",
            TopicKey("robot_7", "imu", "sensor_msgs/msg/Imu", "RIHS01_x", 0, "rmw_zenoh"),
        ),
        (
            "0/robot_7/camera/info/sensor_msgs::msg::dds_::CameraInfo_/RIHS01_x",
            TopicKey(
                "robot_7", "camera/info", "sensor_msgs/msg/CameraInfo", "RIHS01_x", 0, "rmw_zenoh"
            ),
        ),
        (
            "robot_7/ft_sensor/wrench",
            TopicKey(
                "robot_7", "ft_sensor/wrench", "geometry_msgs/msg/WrenchStamped", "", None, "bridge"
            ),
        ),
        (
            "/fleet/robot_7/arm/joint_states",
            TopicKey(
                "fleet/robot_7",
                "arm/joint_states",
                "sensor_msgs/msg/JointState",
                "",
                None,
                "bridge",
            ),
        ),
    ],
)
def test_keys_parse(key, expected):
    parsed = PARSER.parse(key)
    assert parsed == expected
    assert parsed.mcap_topic == f"/{expected.robot}/{expected.topic}"


def test_namespace_depth_applies_to_topics_not_configured():
    key = "0/fleet/robot_7/imu/sensor_msgs::msg::dds_::Imu_/RIHS01_x"
    assert PARSER.parse(key).robot == "fleet"
    deep = KeyParser(DEFAULT_TOPIC_TYPES, namespace_depth=2).parse(key)
    assert (deep.robot, deep.topic) == ("fleet/robot_7", "imu")


@pytest.mark.parametrize(
    ("key", "kind"),
    [
        ("0/robot_7/ft_sensor/wrench/geometry_msgs::dds_::WrenchStamped_/h", "bad_type_name"),
        ("0/robot_7/ft_sensor/wrench/geometry_msgs::srv::dds_::Trigger_/h", "bad_type_name"),
        ("0/robot_7/x/geometry_msgs::msg::dds_::Wrench_Stamped/h", "bad_type_name"),
        ("robot_7/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/h", "bad_key"),
        ("0/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/h", "bad_namespace"),
        ("0/9robot/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/h", "bad_namespace"),
        ("0/r.o/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/h", "bad_key"),
        ("0/../ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/h", "bad_key"),
        ("0/robot_7/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/h/extra", "bad_key"),
        ("robot_7/some/topic", "untyped_topic"),
        ("ft_sensor/wrench", "bad_namespace"),
    ],
)
def test_bad_keys_say_why(key, kind):
    with pytest.raises(BadKeyError) as info:
        PARSER.parse(key)
    assert info.value.kind == kind
    assert key in str(info.value) or kind == "bad_type_name"


def test_type_names_round_trip():
    for ros_type in ("geometry_msgs/msg/WrenchStamped", "cprim_msgs/msg/TeachEvent"):
        assert ros_type_from_dds(dds_type_name(ros_type)) == ros_type
    key = rmw_zenoh_key(0, "robot_7", "ft_sensor/wrench", "geometry_msgs/msg/WrenchStamped", HASH)
    assert key == f"0/robot_7/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/{HASH}"
    assert PARSER.parse(key).msgtype == "geometry_msgs/msg/WrenchStamped"
