"""The primitive record, version 2: version 1's translational part plus a rotational part.

docs/contracts.md#the-primitive-record-version-2. A version-1 record is
:class:`schemas.PrimitiveRecord`, unchanged: it parses and serialises byte for byte as
before. :func:`parse_record` reads either; :func:`record_major_version` refuses, with one
line, a major version this reader does not know (an executor calls it before any motion).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, model_validator

from cprim.schemas.primitive import (
    SCHEMA_VERSION,
    Evidence,
    ExecutionParams,
    PrimitiveRecord,
    Provenance,
    UnitVector3,
    check_axes,
)
from cprim.schemas.rotation import RotationalPart

SCHEMA_VERSION_2: Literal["2"] = "2"
#: Major versions of the primitive record this reader knows.
KNOWN_MAJOR_VERSIONS = (int(SCHEMA_VERSION), int(SCHEMA_VERSION_2))


class UnknownRecordVersionError(ValueError):
    """A primitive record of a major version this reader does not know (one line)."""


class PrimitiveRecordV2(BaseModel):
    """A 6-D compliant motion primitive: version 1's fields and ``rotation``.

    ``direction``, ``compliant_axes``, ``execution``, ``evidence`` and ``provenance`` mean
    what they mean in version 1 (the translation, learned from the motion of the reference
    point); ``rotation`` is the rotational part, absent when the demonstrations carry no
    orientation or no torque.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    schema_version: Literal["2"] = "2"
    frame_id: str = Field(min_length=1)
    direction: UnitVector3
    compliant_axes: list[UnitVector3] = Field(max_length=2)
    execution: ExecutionParams = Field(default_factory=ExecutionParams)
    evidence: Evidence | None = None
    provenance: Provenance | None = None
    rotation: RotationalPart | None = None

    @model_validator(mode="after")
    def _check_axes(self) -> PrimitiveRecordV2:
        check_axes(self.direction, self.compliant_axes)
        return self

    @property
    def major_version(self) -> int:
        """2."""
        return int(self.schema_version)

    @property
    def n_compliant_axes(self) -> int:
        """Number of translational compliant axes (0, 1 or 2)."""
        return len(self.compliant_axes)

    def translational_record(self) -> PrimitiveRecord:
        """The translational part alone, as a version-1 record.

        What a 3-D executor can run; it ignores the rotation (for comparisons, such as the
        3-D primitive beside the 6-D one on the same starts).
        """
        fields = self.model_dump(exclude={"schema_version", "rotation"})
        return PrimitiveRecord.model_validate(fields)


AnyRecord = PrimitiveRecord | PrimitiveRecordV2


def record_tag(body: Any) -> str:
    """Which of :data:`RecordBody` a body is: ``"2"`` for major version 2, else ``"1"``."""
    if isinstance(body, BaseModel):
        version = getattr(body, "schema_version", "")
    elif isinstance(body, Mapping):
        version = body.get("schema_version", "")
    else:
        version = ""
    return "2" if str(version).split(".", 1)[0] == SCHEMA_VERSION_2 else "1"


#: A record of either version, told by ``schema_version`` (a version's body in the API:
#: OpenAPI ``oneOf``; a version-1 record forbids ``rotation``, a version-2 one is "2").
RecordBody = Annotated[
    Annotated[PrimitiveRecord, Tag("1")] | Annotated[PrimitiveRecordV2, Tag("2")],
    Discriminator(record_tag),
]


def record_major_version(data: Mapping[str, Any]) -> int:
    """The major version of a record (``schema_version`` "M" or "M.m"), if this reader knows it.

    Raises
    ------
    UnknownRecordVersionError
        One line: the version is missing, malformed, or not one of
        :data:`KNOWN_MAJOR_VERSIONS`.
    """
    known = ", ".join(map(str, KNOWN_MAJOR_VERSIONS))
    value = data.get("schema_version")
    if not isinstance(value, str):
        raise UnknownRecordVersionError(
            f"primitive record: schema_version is {value!r}, not a string; this reader knows "
            f"major versions {known}"
        )
    major = value.split(".", 1)[0]
    if not major.isdigit() or int(major) not in KNOWN_MAJOR_VERSIONS:
        raise UnknownRecordVersionError(
            f"primitive record: schema_version {value!r} is of a major version this reader "
            f"does not know (it knows {known}): update cprim to run it"
        )
    return int(major)


def parse_record(data: Mapping[str, Any] | str | bytes) -> AnyRecord:
    """Validate a record of any known major version (a mapping, or its JSON text).

    Raises
    ------
    UnknownRecordVersionError
        Before any other check, for a major version this reader does not know.
    pydantic.ValidationError
        The record is invalid for its version.
    ValueError
        The text is not a JSON object.
    """
    if isinstance(data, str | bytes):
        loaded = json.loads(data)
        if not isinstance(loaded, dict):
            raise ValueError("primitive record: not a JSON object")
        data = loaded
    if record_major_version(data) == 1:
        return PrimitiveRecord.model_validate(data)
    return PrimitiveRecordV2.model_validate(data)
