"""The executor and the record's major versions: v1 as before, v2 without rotation as v1,
an unknown major version refused in one line where records are read (file, cache).

Real files and a real cache directory; the API is a dead port (a numbered version in the
cache is used without a request), and `cprim execute --record` runs as a subprocess.
"""

import json
from pathlib import Path

import pytest
from executor_helpers import cprim, dead_url, error_line

from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.executor.cache import PrimitiveCache
from cprim.services.executor.errors import InvalidRecordError
from cprim.services.executor.pull import load_local, pull
from cprim.services.executor.records import load_record, read_record
from cprim.services.executor.refs import parse_ref

GOLDEN_V1 = Path(__file__).parents[2] / "schemas" / "data" / "record_v1_groove.json"
ROTATION = {
    "reference_point_m": [0.0, 0.0, -0.1],
    "direction": [0.0, 0.0, 1.0],
    "compliant_axes": [[1.0, 0.0, 0.0]],
}
UNKNOWN = "of a major version this reader does not know (it knows 1, 2)"


def body(version="1", rotation=None):
    data = json.loads(GOLDEN_V1.read_text())
    data["schema_version"] = version
    if rotation is not None:
        data["rotation"] = rotation
    return data


def write(tmp_path, name, data):
    path = tmp_path / name
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return path


def cache_entry(cache_dir, record_body, name="groove", version=1):
    entry = {
        "ref": f"{name}/{version}",
        "name": name,
        "version": version,
        "etag": '"abc"',
        "fetched_at": "2026-01-01T00:00:00+00:00",
        "record": record_body,
    }
    path = PrimitiveCache(cache_dir).path(parse_ref(f"{name}/{version}"))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(entry))
    return path


def test_a_version_1_file_runs_as_before(tmp_path):
    path = write(tmp_path, "v1.json", GOLDEN_V1.read_text())
    record = load_record(path)
    assert type(record) is PrimitiveRecord
    assert record.model_dump_json() == GOLDEN_V1.read_text()
    pulled = load_local(path)
    assert pulled.record == record
    assert pulled.served == record


def test_a_version_2_file_without_rotation_runs_as_version_1(tmp_path):
    path = write(tmp_path, "v2.json", body("2"))
    served = read_record(path)
    assert isinstance(served, PrimitiveRecordV2)
    record = load_record(path)
    assert record == PrimitiveRecord.model_validate_json(GOLDEN_V1.read_text())
    assert load_local(path).served == served


def test_a_version_2_file_with_rotation_is_read_but_not_run_by_the_3d_backends(tmp_path):
    path = write(tmp_path, "v2r.json", body("2", ROTATION))
    served = read_record(path)
    assert isinstance(served, PrimitiveRecordV2)
    assert served.rotation is not None
    with pytest.raises(InvalidRecordError, match="a version-2 record with a rotational part") as e:
        load_record(path)
    assert str(e.value).startswith(f"{path}: ")
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        (body("3"), f"schema_version '3' is {UNKNOWN}"),
        (body("3.1") | {"nonsense": True}, f"schema_version '3.1' is {UNKNOWN}"),
        ({"schema_version": "0"}, f"schema_version '0' is {UNKNOWN}"),
        ({"frame_id": "base"}, "schema_version is None, not a string"),
        ([1, 2], "not a valid primitive record: not a JSON object"),
    ],
)
def test_a_file_of_an_unknown_major_version_is_refused_in_one_line(tmp_path, data, needle):
    path = write(tmp_path, "record.json", data)
    for reader in (read_record, load_record, load_local):
        with pytest.raises(InvalidRecordError) as caught:
            reader(path)
        message = str(caught.value)
        assert message.startswith(f"{path}: ")
        assert needle in message
        assert "\n" not in message


def test_an_invalid_version_2_file_names_the_field(tmp_path):
    rotation = ROTATION | {"compliant_axes": [[0.0, 0.0, 1.0]]}  # along the direction
    path = write(tmp_path, "bad.json", body("2", rotation))
    with pytest.raises(InvalidRecordError, match=r"bad\.json: not a valid primitive record: "):
        read_record(path)


def test_a_cached_record_of_an_unknown_major_version_is_refused_before_any_request(cache_dir):
    entry = cache_entry(cache_dir, body("3"))
    with pytest.raises(InvalidRecordError) as caught:
        pull("groove/1", dead_url(), cache_dir=cache_dir)
    message = str(caught.value)
    assert message == (
        f"cached groove/1 in {entry}: primitive record: schema_version '3' is {UNKNOWN}: "
        "update cprim to run it; delete it to pull again"
    )


def test_a_cached_version_2_record_without_rotation_runs_as_version_1(cache_dir):
    cache_entry(cache_dir, body("2"))
    pulled = pull("groove/1", dead_url(), cache_dir=cache_dir, warn=pytest.fail)
    assert pulled.source == "cached"
    assert type(pulled.record) is PrimitiveRecord
    assert pulled.record == PrimitiveRecord.model_validate_json(GOLDEN_V1.read_text())
    assert isinstance(pulled.served, PrimitiveRecordV2)


def test_a_cached_version_2_record_with_rotation_is_refused_in_one_line(cache_dir):
    cache_entry(cache_dir, body("2", ROTATION))
    with pytest.raises(InvalidRecordError, match=r"^groove version 1 \(groove/1\): a version-2"):
        pull("groove/1", dead_url(), cache_dir=cache_dir)


def test_cprim_execute_refuses_an_unknown_major_version_in_one_line(tmp_path):
    path = write(tmp_path, "v3.json", body("3"))
    result = cprim(
        tmp_path, "execute", "--record", str(path), "--backend", "sim", "--scene", "funnel"
    )
    assert result.returncode == 2, result.stderr
    assert error_line(result) == (
        f"cprim: error: {path}: primitive record: schema_version '3' is {UNKNOWN}: "
        "update cprim to run it"
    )
    assert result.stdout == ""
