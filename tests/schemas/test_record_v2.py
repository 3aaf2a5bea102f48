"""The primitive record, version 2, beside version 1 (docs/contracts.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive_v2 import (
    KNOWN_MAJOR_VERSIONS,
    PrimitiveRecordV2,
    UnknownRecordVersionError,
    parse_record,
    record_major_version,
)
from cprim.schemas.rotation import RotationalPart

#: A version-1 record written by the main line before version 2 existed (learn(groove_set())).
GOLDEN_V1 = Path(__file__).parent / "data" / "record_v1_groove.json"

ROTATION = {
    "reference_point_m": [0.0, 0.0, -0.1],
    "direction": [0.0, 0.0, 1.0],
    "compliant_axes": [[1.0, 0.0, 0.0]],
}


def v2_body() -> dict[str, object]:
    body = json.loads(GOLDEN_V1.read_text())
    body["schema_version"] = "2"
    body["rotation"] = ROTATION
    return body


def test_a_version_1_record_parses_and_serialises_byte_for_byte() -> None:
    text = GOLDEN_V1.read_text()
    for record in (PrimitiveRecord.model_validate_json(text), parse_record(text)):
        assert type(record) is PrimitiveRecord
        assert record.model_dump_json() == text
    assert "rotation" not in text


def test_a_version_1_record_refuses_a_rotational_part() -> None:
    body = json.loads(GOLDEN_V1.read_text())
    body["rotation"] = ROTATION
    with pytest.raises(ValidationError, match="rotation"):
        parse_record(body)


def test_a_version_2_record_round_trips_and_says_its_version() -> None:
    record = parse_record(v2_body())
    assert isinstance(record, PrimitiveRecordV2)
    assert record.schema_version == "2"
    assert record.major_version == 2
    text = record.model_dump_json()
    assert json.loads(text)["schema_version"] == "2"
    assert parse_record(text) == record
    assert record.rotation is not None
    assert record.rotation.n_compliant_axes == 1


def test_the_translational_part_is_the_version_1_record() -> None:
    record = parse_record(v2_body())
    assert isinstance(record, PrimitiveRecordV2)
    assert record.translational_record().model_dump_json() == GOLDEN_V1.read_text()


def test_a_version_2_record_without_rotation_is_valid() -> None:
    body = v2_body()
    del body["rotation"]
    record = parse_record(body)
    assert isinstance(record, PrimitiveRecordV2)
    assert record.rotation is None


@pytest.mark.parametrize(("version", "expected"), [("1", 1), ("2", 2), ("2.1", 2), ("1.7", 1)])
def test_the_major_version_is_read(version: str, expected: int) -> None:
    assert record_major_version({"schema_version": version}) == expected


@pytest.mark.parametrize("version", ["3", "0", "10.2", "two", "", None, 2])
def test_an_unknown_major_version_is_refused_in_one_line(version: object) -> None:
    with pytest.raises(UnknownRecordVersionError) as caught:
        record_major_version({"schema_version": version})
    message = str(caught.value)
    assert "\n" not in message
    assert repr(version) in message
    assert ", ".join(map(str, KNOWN_MAJOR_VERSIONS)) in message


def test_parse_refuses_an_unknown_version_before_any_other_check() -> None:
    with pytest.raises(UnknownRecordVersionError, match="'3'"):
        parse_record({"schema_version": "3", "nonsense": True})


def test_a_version_2_model_refuses_version_1() -> None:
    body = v2_body()
    body["schema_version"] = "1"
    with pytest.raises(ValidationError, match="schema_version"):
        PrimitiveRecordV2.model_validate(body)


def test_three_rotational_axes_need_a_held_orientation() -> None:
    axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    held = RotationalPart.model_validate(
        {"reference_point_m": [0, 0, 0], "direction": None, "compliant_axes": axes}
    )
    assert held.n_compliant_axes == 3
    with pytest.raises(ValidationError, match="at most 2 beside a direction"):
        RotationalPart.model_validate(
            {"reference_point_m": [0, 0, 0], "direction": [0, 0, 1], "compliant_axes": axes}
        )


@pytest.mark.parametrize(
    ("direction", "axes", "message"),
    [
        ([0, 0, 1], [[0.0, 0.6, 0.8]], r"rotation.compliant_axes\[0\] is not orthogonal"),
        (None, [[1.0, 0.0, 0.0], [0.8, 0.6, 0.0]], "rotation.compliant_axes are not orthogonal"),
        (None, [[1.0, 1.0, 0.0]], "unit"),
    ],
)
def test_bad_rotational_axes_are_named(
    direction: list[float] | None, axes: list[list[float]], message: str
) -> None:
    with pytest.raises(ValidationError, match=message):
        RotationalPart.model_validate(
            {"reference_point_m": [0, 0, 0], "direction": direction, "compliant_axes": axes}
        )


def test_the_reference_point_is_required_and_finite() -> None:
    with pytest.raises(ValidationError, match="reference_point_m"):
        RotationalPart.model_validate({"direction": None, "compliant_axes": []})
    with pytest.raises(ValidationError, match="reference_point_m"):
        RotationalPart.model_validate(
            {"reference_point_m": [0, float("nan"), 0], "direction": None, "compliant_axes": []}
        )
