"""ImpedanceCommand version 2 (a pose set-point, 6x6 gains): its CDR codec beside version 1.

The codec round-trips; a version-1 reader refuses every version-2 command in one line
(never follows it); the bytes say which version they are; on Zenoh the version-2 key
differs from version 1's in its type chunk only, so a robot's ``impedance/command/**``
subscription sees both (a real session pair on loopback).
"""

import threading

import numpy as np
import pytest
from harness.launch import free_port
from helpers import wait_until
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from cprim.services.robotbus import keys
from cprim.services.robotbus.errors import BadMessageError
from cprim.services.robotbus.messages import (
    CommandMode,
    ImpedanceCommand,
    ImpedanceCommandV2,
    command_version,
    deserialize_command,
    deserialize_command_v2,
    serialize_command,
    serialize_command_v2,
)
from cprim.services.robotbus.session import open_session

values = st.floats(-1e4, 1e4, allow_nan=False)
unit = (
    st.tuples(*[st.floats(-1.0, 1.0)] * 4)
    .map(np.array)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: tuple(float(v) for v in q / np.linalg.norm(q)))
)
names = st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=40)


@st.composite
def commands(draw):
    return ImpedanceCommandV2(
        stamp_ns=draw(st.integers(0, (2**31 - 1) * 1_000_000_000)),
        frame_id=draw(names),
        mode=draw(st.sampled_from(CommandMode)),
        setpoint_m=draw(st.tuples(values, values, values)),
        setpoint_xyzw=draw(unit),
        reference_point_m=draw(st.tuples(values, values, values)),
        stiffness=tuple(draw(st.lists(values, min_size=36, max_size=36))),
        damping=tuple(draw(st.lists(values, min_size=36, max_size=36))),
        execution_id=draw(names),
    )


@seed(71)
@settings(max_examples=150, deadline=None)
@given(commands())
def test_the_codec_round_trips_and_a_version_1_reader_refuses_it_in_one_line(command):
    payload = serialize_command_v2(command)
    assert command_version(payload) == 2
    decoded = deserialize_command_v2(payload)
    assert decoded.stamp_ns == command.stamp_ns
    assert decoded.setpoint_xyzw == pytest.approx(command.setpoint_xyzw, abs=0)
    assert decoded == command
    with pytest.raises(BadMessageError) as caught:
        deserialize_command(payload)  # what a robot that knows version 1 only runs
    message = str(caught.value)
    assert "\n" not in message
    assert "cprim_msgs/msg/ImpedanceCommand" in message


def test_version_1_is_unchanged_and_refused_by_the_version_2_reader():
    command = ImpedanceCommand(
        12, "base", CommandMode.IMPEDANCE, (0.1, 0.2, 0.3), (500.0,) * 9, (15.0,) * 9, "run"
    )
    payload = serialize_command(command)
    assert command_version(payload) == 1
    assert deserialize_command(payload) == command
    with pytest.raises(BadMessageError, match=r"version 1, not 2 \(a version-1 command\?\)$"):
        deserialize_command_v2(payload)


def _command(**changes):
    fields = {
        "stamp_ns": 1,
        "frame_id": "base",
        "mode": CommandMode.IMPEDANCE,
        "setpoint_m": (0.0, 0.0, 0.1),
        "setpoint_xyzw": (0.0, 0.0, 0.0, 1.0),
        "reference_point_m": (0.0, 0.0, -0.1),
        "stiffness": tuple(np.eye(6).reshape(36) * 500.0),
        "damping": tuple(np.eye(6).reshape(36) * 10.0),
    }
    return ImpedanceCommandV2(**(fields | changes))


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"setpoint_xyzw": (0.0, 0.0, 0.0, 2.0)}, "setpoint.orientation has norm 2, not a unit"),
        ({"stiffness": (float("nan"),) * 36}, "a set-point, reference point or gain is not"),
        ({"reference_point_m": (0.0, float("inf"), 0.0)}, "reference point or gain is not fin"),
    ],
)
def test_a_bad_version_2_command_is_refused_in_one_line(changes, needle):
    with pytest.raises(BadMessageError, match=needle) as caught:
        deserialize_command_v2(serialize_command_v2(_command(**changes)))
    assert "\n" not in str(caught.value)


def test_bytes_that_are_no_command_are_refused_in_one_line():
    for payload in (b"", b"\x00\x01\x00\x00", b"\x00\x01\x00\x00" + bytes(12)):
        with pytest.raises(BadMessageError, match="ImpedanceCommand: "):
            command_version(payload)
    good = bytearray(serialize_command_v2(_command()))
    at = 4 + 12 + len("base") + 1
    good[at] = 7
    with pytest.raises(BadMessageError, match="byte 7 after the header is no known mode"):
        command_version(bytes(good))
    good[at] = 2
    good[at + 1] = 5  # the mode
    with pytest.raises(BadMessageError, match="unknown mode 5"):
        deserialize_command_v2(bytes(good))
    with pytest.raises(BadMessageError, match="not a valid cprim_msgs/msg/ImpedanceCommandV2"):
        deserialize_command_v2(bytes(good[:40]))


def test_on_zenoh_a_version_1_subscription_sees_both_and_tells_them_apart():
    v1_key = keys.publish_key("r7", keys.COMMAND)
    v2_key = keys.publish_key("r7", keys.COMMAND, ros_type=keys.COMMAND_V2_TYPE)
    assert (
        v1_key
        == "0/r7/impedance/command/cprim_msgs::msg::dds_::ImpedanceCommand_/TypeHashNotSupported"
    )
    assert v2_key == v1_key.replace("ImpedanceCommand_", "ImpedanceCommandV2_")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    robot = open_session("peer", [endpoint], [])
    executor = open_session("peer", [], [endpoint])
    received = []
    lock = threading.Lock()

    def on_sample(sample):
        with lock:
            received.append((str(sample.key_expr), sample.payload.to_bytes()))

    try:
        subscriber = robot.declare_subscriber(keys.subscribe_key("r7", keys.COMMAND), on_sample)
        wait_until(executor.info.peers_zid, what="a connection to the robot")
        v1 = serialize_command(
            ImpedanceCommand(1, "base", CommandMode.HOLD, (0, 0, 0), (0.0,) * 9, (0.0,) * 9)
        )
        v2 = serialize_command_v2(_command())

        def delivered():
            executor.put(v1_key, v1)
            executor.put(v2_key, v2)
            with lock:
                return {key for key, _ in received} == {v1_key, v2_key}

        wait_until(delivered, what="both commands at the robot")
        with lock:
            samples = dict(received)
        assert deserialize_command(samples[v1_key]).mode is CommandMode.HOLD
        assert command_version(samples[v2_key]) == 2
        assert deserialize_command_v2(samples[v2_key]) == _command()
        with pytest.raises(BadMessageError):
            deserialize_command(samples[v2_key])
        subscriber.undeclare()
    finally:
        executor.close()
        robot.close()
