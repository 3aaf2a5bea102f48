"""A cheap validity check of CDR payloads: encapsulation header and size, no decoding.

The recorder stores payloads as received, so it only needs to know that a payload *could*
decode as its type: the 4-byte encapsulation header names plain CDR (big- or
little-endian, as ROS 2 writes), and walking the type's layout — fixed-size blocks,
string and sequence lengths — ends inside the payload with at most 3 bytes of padding left
(the slack rosbags' reader accepts). This catches payloads that are not CDR, cut short, or
of another, larger type, at a cost of a few operations per string or sequence; nothing is
decoded. Alignment is XCDR1's (8-byte primitives align to 8), counted from the end of the
encapsulation header.
"""

from __future__ import annotations

import struct
from typing import Any

from rosbags.interfaces import Nodetype

from cprim.services.ingest.errors import UnsupportedTypeError

_PRIMITIVE_SIZE = {
    "bool": 1,
    "byte": 1,
    "char": 1,
    "int8": 1,
    "uint8": 1,
    "int16": 2,
    "uint16": 2,
    "int32": 4,
    "uint32": 4,
    "int64": 8,
    "uint64": 8,
    "float32": 4,
    "float64": 8,
}
_HEADER_SIZE = 4
_MAX_PADDING = 3
_UINT32 = {True: struct.Struct("<I"), False: struct.Struct(">I")}

# Plan operations: tuples whose first item is one of these.
_FIXED = 0  # (_FIXED, alignment, size)
_STRING = 1  # (_STRING,)
_SEQ_FIXED = 2  # (_SEQ_FIXED, alignment, element size)
_REPEAT = 3  # (_REPEAT, count or -1 for a sequence, element plan)

Plan = tuple[tuple[Any, ...], ...]


def _base_ops(name: str) -> list[tuple[Any, ...]]:
    if name == "string":
        return [(_STRING,)]
    size = _PRIMITIVE_SIZE.get(name)
    if size is None:
        raise UnsupportedTypeError(name)
    return [(_FIXED, size, size)]


def _element_ops(store: Any, node: tuple[Any, Any]) -> list[tuple[Any, ...]]:
    nodetype, detail = node
    if nodetype == Nodetype.BASE:
        return _base_ops(detail[0])
    if nodetype == Nodetype.NAME:
        return _type_ops(store, detail)
    raise UnsupportedTypeError(str(nodetype))


def _type_ops(store: Any, msgtype: str) -> list[tuple[Any, ...]]:
    ops: list[tuple[Any, ...]] = []
    for _name, (nodetype, detail) in store.fielddefs[msgtype][1]:
        if nodetype in (Nodetype.BASE, Nodetype.NAME):
            ops.extend(_element_ops(store, (nodetype, detail)))
            continue
        element, count = detail
        sub = _merge(_element_ops(store, element))
        if nodetype == Nodetype.ARRAY:
            if len(sub) == 1 and sub[0][0] == _FIXED:
                ops.append((_FIXED, sub[0][1], sub[0][2] * count))
            else:
                ops.append((_REPEAT, count, tuple(sub)))
        elif nodetype == Nodetype.SEQUENCE:
            if len(sub) == 1 and sub[0][0] == _FIXED:
                ops.append((_SEQ_FIXED, sub[0][1], sub[0][2]))
            else:
                ops.append((_REPEAT, -1, tuple(sub)))
        else:
            raise UnsupportedTypeError(str(nodetype))
    return ops


def _merge(ops: list[tuple[Any, ...]]) -> list[tuple[Any, ...]]:
    """Merge neighbouring fixed blocks that need no padding between them."""
    merged: list[tuple[Any, ...]] = []
    for op in ops:
        if merged and op[0] == _FIXED and merged[-1][0] == _FIXED:
            _, align, size = merged[-1]
            if op[1] <= align and size % op[1] == 0:
                merged[-1] = (_FIXED, align, size + op[2])
                continue
        merged.append(op)
    return merged


def compile_plan(store: Any, msgtype: str) -> Plan:
    """Return the layout plan of ``msgtype`` from a rosbags typestore.

    Raises
    ------
    UnsupportedTypeError
        If the type has a field the walker does not handle.
    KeyError
        If the typestore does not know ``msgtype``.
    """
    return tuple(_merge(_type_ops(store, msgtype)))


def _walk(plan: Plan, data: bytes, pos: int, limit: int, little: bool) -> int:
    """Return the body offset where ``plan`` ends, starting at body offset ``pos``."""
    uint32 = _UINT32[little]
    for op in plan:
        kind = op[0]
        if kind == _FIXED:
            align = op[1]
            pos = ((pos + align - 1) & -align) + op[2]
        elif kind == _STRING:
            pos = (pos + 3) & -4
            pos += 4 + uint32.unpack_from(data, _HEADER_SIZE + pos)[0]
        elif kind == _SEQ_FIXED:
            pos = (pos + 3) & -4
            count = uint32.unpack_from(data, _HEADER_SIZE + pos)[0]
            pos += 4
            if count:  # an empty sequence has no padding after its length
                align = op[1]
                pos = ((pos + align - 1) & -align) + count * op[2]
        else:
            count = op[1]
            if count < 0:
                pos = (pos + 3) & -4
                count = uint32.unpack_from(data, _HEADER_SIZE + pos)[0]
                pos += 4
                if count > limit - pos:  # every element takes at least one byte
                    return limit + 1
            for _ in range(count):
                pos = _walk(op[2], data, pos, limit, little)
                if pos > limit:
                    return pos
        if pos > limit:
            return pos
    return pos


class CdrCheck:
    """The validity check of one message type's payloads.

    Parameters
    ----------
    plan
        The type's layout (:func:`compile_plan`), or ``None`` to check only the header.
    """

    def __init__(self, plan: Plan | None) -> None:
        self._plan = plan

    def problem(self, payload: bytes) -> str | None:
        """Return ``None`` if ``payload`` may be valid, else the kind of problem.

        Kinds: ``not_cdr`` (shorter than the header, or not a plain-CDR header),
        ``truncated`` (the layout runs past the end), ``size_mismatch`` (more than 3 bytes
        left over after the layout: another type, or garbage).
        """
        size = len(payload)
        if size < _HEADER_SIZE or payload[0] != 0 or payload[1] > 1:
            return "not_cdr"
        if self._plan is None:
            return None
        limit = size - _HEADER_SIZE
        try:
            end = _walk(self._plan, payload, 0, limit, payload[1] == 1)
        except struct.error:
            return "truncated"
        if end > limit:
            return "truncated"
        if limit - end > _MAX_PADDING:
            return "size_mismatch"
        return None
