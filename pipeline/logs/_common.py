"""What every log reader returns, and the one place a ``Demonstration`` is built from a file.

Building goes through :func:`build_demonstration`, which turns pydantic's
``ValidationError`` into a one-line :class:`~pipeline.errors.InvalidDemonstrationError`
naming the file, the stream (topic or columns), the field and the sample index.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.schemas.demonstration import Demonstration

#: Which stream each ``Demonstration`` field belongs to.
POSE_FIELDS = ("pose_t_ns", "position_m", "orientation_xyzw")
WRENCH_FIELDS = ("wrench_t_ns", "force_n", "torque_nm")

_VALUE_ERROR_PREFIX = "Value error, "
_FIELD_PREFIX = re.compile(r"^(\w+): ")
_SAMPLE = re.compile(r"\bsample (\d+)\b")


@dataclass(frozen=True)
class LoadedDemonstration:
    """One demonstration read from one file, with what a person should know about it.

    Attributes
    ----------
    demonstration
        The validated demonstration; its ``source`` is the file path.
    warnings
        One-line messages about things that were recovered or assumed (a truncated file,
        log times used for missing stamps, differing frames).
    wrench_frame_id
        The wrench headers' frame where it is not ``demonstration.frame_id`` (a sensor frame
        the wrench was never rotated out of), else ``None``.
    """

    demonstration: Demonstration
    warnings: tuple[str, ...] = ()
    wrench_frame_id: str | None = None


def _describe_error(
    error: Mapping[str, Any],
    stream_labels: Mapping[str, str],
    line_numbers: Sequence[int] | None,
) -> str:
    message = str(error.get("msg", "invalid value")).removeprefix(_VALUE_ERROR_PREFIX)
    loc = error.get("loc", ())
    field = str(loc[0]) if loc else ""
    prefixed = _FIELD_PREFIX.match(message)
    if prefixed:
        field = prefixed.group(1)
    elif field:
        message = f"{field}: {message}"
    if line_numbers is not None:
        sample = _SAMPLE.search(message)
        if sample and int(sample.group(1)) < len(line_numbers):
            message = f"{message} (line {line_numbers[int(sample.group(1))]})"
    stream = stream_labels.get("pose" if field in POSE_FIELDS else "wrench", "")
    if field in POSE_FIELDS + WRENCH_FIELDS and stream:
        return f"{stream}: {message}"
    return message


def build_demonstration(
    source: str,
    fields: Mapping[str, Any],
    *,
    stream_labels: Mapping[str, str] | None = None,
    line_numbers: Sequence[int] | None = None,
) -> Demonstration:
    """Validate ``fields`` into a ``Demonstration`` whose ``source`` is ``source``.

    Parameters
    ----------
    source
        The file path, used as ``Demonstration.source`` and as the prefix of every message.
    fields
        The other ``Demonstration`` fields (arrays as described on the model).
    stream_labels
        Where each stream came from, keyed ``"pose"`` and ``"wrench"``, e.g.
        ``{"pose": "topic /tcp_pose"}``; put in front of the field name in messages.
    line_numbers
        Length N: the file line of each sample, for text formats; messages that name a
        sample then also name its line.

    Raises
    ------
    InvalidDemonstrationError
        If validation fails; one line: ``<file>: <stream>: <field>: <reason>``.
    """
    try:
        return Demonstration(source=source, **fields)
    except ValidationError as exc:
        errors = exc.errors(include_url=False, include_input=False)
        first = _describe_error(errors[0], stream_labels or {}, line_numbers)
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise InvalidDemonstrationError(f"{source}: {first}{more}") from exc
