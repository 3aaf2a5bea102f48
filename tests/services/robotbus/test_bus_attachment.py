"""rmw_zenoh's attachment, as Zenoh's own serializer writes it (both layouts rmw_zenoh used)."""

from __future__ import annotations

import pytest
from zenoh.ext import Int64, UInt8, z_serialize

from cprim.services.robotbus import attachment

GID = bytes(range(100, 116))


def current(seq: int, stamp: int, gid: bytes = GID) -> bytes:
    # zenoh-cpp's Serializer: int64, int64, std::array<uint8_t, 16> (a sequence of uint8).
    return z_serialize((Int64(seq), Int64(stamp), [UInt8(b) for b in gid])).to_bytes()


def keyed(seq: int, stamp: int, gid: bytes = GID) -> bytes:
    # the earlier layout: each value after its name; the GID as a byte buffer.
    return z_serialize(
        ("sequence_number", Int64(seq), "source_timestamp", Int64(stamp), "source_gid", gid)
    ).to_bytes()


@pytest.mark.parametrize("layout", [current, keyed])
@pytest.mark.parametrize(
    ("seq", "stamp"), [(0, 0), (1, 1_700_000_000_123_456_789), (2**63 - 1, 2**62), (-5, -1)]
)
def test_both_layouts_decode(layout, seq, stamp):
    data = layout(seq, stamp)
    assert attachment.decode(data) == attachment.Attachment(seq, stamp, GID)
    assert attachment.decode_fields(data) == (seq, stamp)


def test_encode_is_what_zenoh_serializes():
    assert attachment.encode(7, 123, GID) == current(7, 123)
    assert len(current(7, 123)) == 33
    with pytest.raises(ValueError, match="16 bytes"):
        attachment.encode(7, 123, b"short")


@pytest.mark.parametrize(
    "data",
    [
        b"",
        b"\x00" * 33,  # right size, but the GID length byte is not 16
        current(1, 2)[:-1],
        keyed(1, 2)[:-3],
        keyed(1, 2) + b"\x00",
        keyed(1, 2, gid=bytes(8)),
        keyed(1, 2).replace(b"sequence_number", b"sequence_numbeR"),
        z_serialize(("source_timestamp", Int64(1))).to_bytes(),
        b"\xff" * 40,
    ],
)
def test_anything_else_is_none(data):
    assert attachment.decode(data) is None
    assert attachment.decode_fields(data) is None
