"""The cheap CDR check against every message type rosbags knows, serialised by rosbags."""

from __future__ import annotations

import random

import numpy as np
import pytest
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore

from cprim.services.ingest.cdr_check import CdrCheck, compile_plan

STORE = get_typestore(Stores.ROS2_HUMBLE)
NUMPY = {
    "float64": np.float64,
    "float32": np.float32,
    "uint8": np.uint8,
    "int8": np.int8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
}
MESSAGE_TYPES = sorted(name for name in STORE.fielddefs if "/msg/" in name)


def value(node, detail, rnd):
    if node == Nodetype.BASE:
        name = detail[0]
        if name == "string":
            return "x" * rnd.randint(0, 9)
        if name == "bool":
            return bool(rnd.randint(0, 1))
        return rnd.random() if name.startswith("float") else rnd.randint(0, 100)
    if node == Nodetype.NAME:
        return message(detail, rnd)
    (element, element_detail), count = detail
    n = count if node == Nodetype.ARRAY else rnd.randint(0, 3)
    if element == Nodetype.BASE and element_detail[0] != "string":
        return np.array(
            [value(element, element_detail, rnd) for _ in range(n)], dtype=NUMPY[element_detail[0]]
        )
    return [value(element, element_detail, rnd) for _ in range(n)]


def message(msgtype, rnd):
    fields = STORE.fielddefs[msgtype][1]
    return STORE.types[msgtype](**{name: value(n, d, rnd) for name, (n, d) in fields})


def samples(msgtype, k=4):
    rnd = random.Random(msgtype)  # noqa: S311 - test data, not secrets
    out = []
    for _ in range(k):
        try:
            out.append(
                bytes(
                    STORE.serialize_cdr(
                        message(msgtype, rnd), msgtype, little_endian=rnd.random() < 0.7
                    )
                )
            )
        except (ValueError, TypeError, OverflowError):  # a constrained field the generator misses
            continue
    return out


def test_every_message_type_passes_and_every_cut_is_caught():
    checked = 0
    for msgtype in MESSAGE_TYPES:
        check = CdrCheck(compile_plan(STORE, msgtype))
        for payload in samples(msgtype):
            assert check.problem(payload) is None, msgtype
            for cut in {1, 2, 3, len(payload) // 2, len(payload) - 4}:
                if 0 < cut <= len(payload) - 4:
                    assert check.problem(payload[:-cut]) == "truncated", (msgtype, cut)
            assert check.problem(payload + bytes(3)) is None  # rosbags' own slack
            assert check.problem(payload + bytes(8)) == "size_mismatch", msgtype
            checked += 1
    assert len(MESSAGE_TYPES) >= 150
    assert checked > 500


@pytest.mark.parametrize(
    "payload",
    [
        b"",
        b"\x00",
        b"\x00\x01\x00",
        b"\x01\x00\x00\x00" + bytes(64),
        b"\x00\x02\x00\x00" + bytes(64),
        b"hello, world",
    ],
)
def test_not_cdr(payload):
    check = CdrCheck(compile_plan(STORE, "geometry_msgs/msg/WrenchStamped"))
    assert check.problem(payload) == "not_cdr"
    assert CdrCheck(None).problem(payload) == "not_cdr"


def test_another_type_of_a_different_size_is_caught():
    pose = samples("geometry_msgs/msg/PoseStamped", 1)[0]
    assert (
        CdrCheck(compile_plan(STORE, "geometry_msgs/msg/WrenchStamped")).problem(pose)
        == "size_mismatch"
    )


def test_a_huge_sequence_length_is_truncated_not_a_hang():
    (payload,) = samples("sensor_msgs/msg/JointState", 1)
    check = CdrCheck(compile_plan(STORE, "sensor_msgs/msg/JointState"))
    # header: stamp (8) + frame_id length (4) + frame; then the names sequence length.
    frame_length = int.from_bytes(payload[12:16], "little" if payload[1] else "big")
    offset = 4 + ((8 + 4 + frame_length + 3) & -4)
    forged = (
        payload[:offset]
        + (2**32 - 1).to_bytes(4, "little" if payload[1] else "big")
        + payload[offset + 4 :]
    )
    assert check.problem(forged) == "truncated"
