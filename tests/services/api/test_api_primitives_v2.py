"""Version-2 records through the API, against live servers (SQLite, PostgreSQL).

Peg recordings (orientation and torque) learn a version-2 record, served as learned by
number and alias with its ETag; funnel logs (no orientation or torque) still learn
version 1; a request's version-2 fields are validated (422 naming the field).
"""

import pytest
from api_helpers import assert_error, unique, upload

from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.registry.versions import body_schema_version


@pytest.mark.parametrize(
    ("head", "version"),
    [
        ('{"schema_version":"2","frame_id":"base"', "2"),
        ('{"schema_version":"1","frame_id":"base"', "1"),
        ('{ "schema_version" : "1.3", "frame_id"', "1.3"),
        ('{"frame_id":"base","schema_version":"1"', None),  # not written by cprim
        ("", None),
        (None, None),
    ],
)
def test_the_version_is_read_from_the_head_of_the_body(head, version):
    assert body_schema_version(head) == version


@pytest.fixture
def peg_logs(client, peg_recordings):
    return [{"log_id": upload(client, path)} for path in peg_recordings.paths]


def v2_fields(peg_recordings):
    return {
        "reference_point_m": list(peg_recordings.reference_point_m),
        "rotation_params": peg_recordings.rotation_params.model_dump(mode="json"),
    }


def learn(client, name, demonstrations, **extra):
    return client.post(
        "/primitives",
        params={"wait": 120},
        json={"name": name, "demonstrations": demonstrations, **extra},
    )


def test_peg_logs_learn_a_version_2_record_served_by_number_and_alias(
    client, peg_logs, peg_recordings
):
    name = unique("peg")
    answer = learn(client, name, peg_logs, **v2_fields(peg_recordings))
    assert answer.status_code == 201, answer.text
    body = answer.json()
    assert body["schema_version"] == "2"
    record = PrimitiveRecordV2.model_validate(body)
    rotation = record.rotation
    assert rotation is not None
    assert rotation.reference_point_m == peg_recordings.reference_point_m
    assert rotation.evidence is not None
    assert rotation.evidence.params == peg_recordings.rotation_params
    assert record.direction[2] < -0.99  # the hole's axis: down
    numbered = client.get(f"/primitives/{name}/versions/1")
    latest = client.get(f"/primitives/{name}@latest")
    for served in (numbered, latest):
        assert served.status_code == 200
        assert served.content == answer.content  # as learned, byte for byte
        assert served.headers["etag"] == answer.headers["etag"]
    again = client.get(
        f"/primitives/{name}@latest", headers={"If-None-Match": latest.headers["etag"]}
    )
    assert again.status_code == 304
    (version,) = client.get(f"/primitives/{name}").json()["versions"]
    assert version["n_compliant_axes"] == record.n_compliant_axes  # translational, as v1
    assert version["schema_version"] == "2"  # read from the stored body's head


def test_peg_logs_learn_version_1_when_asked(client, peg_logs):
    answer = learn(client, unique("peg"), peg_logs, translation_only=True)
    assert answer.status_code == 201, answer.text
    assert answer.json()["schema_version"] == "1"
    assert "rotation" not in answer.json()
    PrimitiveRecord.model_validate(answer.json())


def test_version_1_data_still_learns_version_1(client, logs):
    demonstrations = [{"log_id": logs["funnel-0"]}, {"log_id": logs["funnel-90"]}]
    name = unique("funnel")
    answer = learn(client, name, demonstrations)
    assert answer.status_code == 201, answer.text
    assert answer.json()["schema_version"] == "1"
    assert "rotation" not in answer.json()
    PrimitiveRecord.model_validate(answer.json())
    (version,) = client.get(f"/primitives/{name}").json()["versions"]
    assert version["schema_version"] == "1"


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        ({"reference_point_m": [0.0, 0.0]}, "reference_point_m[2]"),
        ({"reference_point_m": [0.0, "nan", 0.0]}, "reference_point_m[1]"),
        ({"reference_point_m": [0.0, 0.0, -10.5]}, "reference_point_m[2]"),  # off the tool
        ({"rotation_params": {"contact_torque_nm": -1.0}}, "rotation_params.contact_torque_nm"),
        ({"rotation_params": {"no_such": 1.0}}, "rotation_params.no_such"),
        ({"reference_point_m": [0.0, 0.0, -0.06], "translation_only": True}, "translation_only"),
    ],
)
def test_bad_version_2_fields_are_422_naming_the_field(client, logs, extra, field):
    answer = learn(client, unique("bad"), [{"log_id": logs["funnel-0"]}], **extra)
    assert_error(answer, 422, "invalid_request", field)


def test_a_reference_point_for_version_1_data_fails_the_job_saying_why(client, logs):
    answer = learn(
        client, unique("funnel"), [{"log_id": logs["funnel-0"]}], reference_point_m=[0, 0, -0.06]
    )
    error = assert_error(answer, 422, "invalid_parameter")
    assert "reference_point_m" in error["message"]
    assert "no orientation and torque" in error["message"]
