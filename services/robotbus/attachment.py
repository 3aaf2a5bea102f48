"""rmw_zenoh's per-sample attachment: sequence number, source timestamp and publisher GID.

rmw_zenoh (``rmw_zenoh_cpp/src/detail/attachment_helpers.cpp``) attaches to every published
sample three values written with Zenoh's serializer (``zenoh::ext::Serializer``):

- current layout (rolling/kilted, and jazzy since the switch to zenoh-cpp): ``int64``
  sequence number, ``int64`` source timestamp (ns since the Unix epoch, from the system
  clock at publish time), and the 16-byte GID as ``std::array<uint8_t, 16>``, which the
  serializer writes as a sequence: a LEB128 length (one byte, ``0x10``) and the 16 bytes.
  Integers are little-endian. 8 + 8 + 1 + 16 = 33 bytes.
- earlier layout (first zenoh-c 1.x releases): each value preceded by its name as a
  serialized string (LEB128 length + UTF-8): ``"sequence_number"``, int64,
  ``"source_timestamp"``, int64, ``"source_gid"``, byte buffer (LEB128 length + bytes).
  77 bytes.

Both decode here; anything else is ``None`` and the recorder falls back to its own counter
and the receive time.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

#: Size of a ROS 2 GID (``RMW_GID_STORAGE_SIZE``).
GID_SIZE = 16

_CURRENT = struct.Struct("<qqB16s")
_INT64 = struct.Struct("<q")
_KEYS = (b"sequence_number", b"source_timestamp", b"source_gid")


@dataclass(frozen=True)
class Attachment:
    """The decoded attachment of one sample.

    Attributes
    ----------
    sequence_number
        The publisher's message counter (int64).
    source_timestamp_ns
        Publish time, nanoseconds since the Unix epoch (int64).
    gid
        The publisher's 16-byte GID.
    """

    sequence_number: int
    source_timestamp_ns: int
    gid: bytes


def encode(sequence_number: int, source_timestamp_ns: int, gid: bytes) -> bytes:
    """Return the current rmw_zenoh attachment bytes (33 bytes)."""
    if len(gid) != GID_SIZE:
        raise ValueError(f"a GID has {GID_SIZE} bytes, not {len(gid)}")
    return _CURRENT.pack(sequence_number, source_timestamp_ns, GID_SIZE, gid)


def decode_fields(data: bytes) -> tuple[int, int] | None:
    """Return (sequence number, source timestamp ns) of an attachment, or ``None``.

    The recorder's fast path: the current layout is one length test and one unpack.
    """
    if len(data) == _CURRENT.size and data[16] == GID_SIZE:
        sequence, stamp, _length, _gid = _CURRENT.unpack(data)
        return sequence, stamp
    decoded = _decode_keyed(data)
    if decoded is None:
        return None
    return decoded.sequence_number, decoded.source_timestamp_ns


def decode(data: bytes) -> Attachment | None:
    """Decode an attachment of either layout; ``None`` if it is neither."""
    if len(data) == _CURRENT.size and data[16] == GID_SIZE:
        sequence, stamp, _length, gid = _CURRENT.unpack(data)
        return Attachment(sequence, stamp, gid)
    return _decode_keyed(data)


def _read_leb128(data: bytes, pos: int) -> tuple[int, int]:
    value, shift = 0, 0
    while True:
        if pos >= len(data) or shift > 28:
            raise ValueError("bad LEB128 length")
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return value, pos
        shift += 7


def _read_bytes(data: bytes, pos: int) -> tuple[bytes, int]:
    length, pos = _read_leb128(data, pos)
    if pos + length > len(data):
        raise ValueError("truncated field")
    return data[pos : pos + length], pos + length


def _read_int64(data: bytes, pos: int) -> tuple[int, int]:
    if pos + _INT64.size > len(data):
        raise ValueError("truncated int64")
    return _INT64.unpack_from(data, pos)[0], pos + _INT64.size


def _decode_keyed(data: bytes) -> Attachment | None:
    """Decode the earlier, named layout; ``None`` if ``data`` is not of it."""
    try:
        numbers: list[int] = []
        pos = 0
        for key in _KEYS[:2]:
            name, pos = _read_bytes(data, pos)
            if name != key:
                return None
            number, pos = _read_int64(data, pos)
            numbers.append(number)
        name, pos = _read_bytes(data, pos)
        if name != _KEYS[2]:
            return None
        gid, pos = _read_bytes(data, pos)
    except ValueError:
        return None
    if pos != len(data) or len(gid) != GID_SIZE:
        return None
    return Attachment(numbers[0], numbers[1], gid)
