import json

import numpy as np
import pytest
from pydantic import ValidationError

from cprim.schemas import Demonstration, LearningParams, PrimitiveRecord


def demo(**changes):
    t = np.arange(5) * 10_000_000
    fields = {
        "pose_t_ns": t,
        "position_m": np.zeros((5, 3)),
        "wrench_t_ns": t,
        "force_n": np.zeros((5, 3)),
    }
    return Demonstration(**(fields | changes))


def test_demonstration_arrays_are_read_only_float64():
    d = demo(position_m=[[0, 0, 0]] * 5)
    assert d.position_m.dtype == np.float64
    assert d.pose_t_ns.dtype == np.int64
    with pytest.raises(ValueError, match="read-only"):
        d.position_m[0, 0] = 1.0


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"force_n": [[0, 0, 0]] * 4 + [[0, np.nan, 0]]}, "sample 4 is not finite"),
        ({"position_m": [[0, 0, np.inf]] + [[0, 0, 0]] * 4}, "sample 0 is not finite"),
        ({"pose_t_ns": [0, 1, 1, 2, 3]}, "sample 2"),
        ({"pose_t_ns": [0], "position_m": [[0, 0, 0]]}, "at least 2 samples"),
        ({"force_n": np.zeros((4, 3))}, "4 samples but 5 timestamps"),
        ({"force_n": np.zeros((5, 2))}, r"shape \(N, 3\)"),
        ({"orientation_xyzw": [[0, 0, 0, 2.0]] * 5}, "unit quaternion"),
        ({"pose_t_ns": [0.5, 1, 2, 3, 4]}, "integer nanoseconds"),
        ({"frame_id": ""}, "frame_id"),
    ],
)
def test_demonstration_rejects(changes, message):
    with pytest.raises(ValidationError, match=message):
        demo(**changes)


def test_quaternions_are_normalised_within_tolerance():
    d = demo(orientation_xyzw=[[0, 0, 0, 1.0005]] * 5)
    np.testing.assert_allclose(np.linalg.norm(d.orientation_xyzw, axis=1), 1.0)


def test_demonstration_json_round_trip():
    d = demo(position_m=np.arange(15.0).reshape(5, 3) * 0.01)
    again = Demonstration.model_validate_json(d.model_dump_json())
    np.testing.assert_array_equal(again.position_m, d.position_m)
    np.testing.assert_array_equal(again.pose_t_ns, d.pose_t_ns)


RECORD = {"frame_id": "base", "direction": [0, 0, -1], "compliant_axes": [[1, 0, 0], [0, 1, 0]]}


def test_record_round_trip_and_json_keys():
    record = PrimitiveRecord.model_validate(RECORD)
    data = json.loads(record.model_dump_json())
    assert data["direction"] == [0.0, 0.0, -1.0]
    assert data["compliant_axes"] == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    assert PrimitiveRecord.model_validate_json(record.model_dump_json()) == record


def test_record_normalises_nearly_unit_vectors():
    record = PrimitiveRecord.model_validate(RECORD | {"direction": [0, 0, -1.0004]})
    assert record.direction == (0.0, 0.0, -1.0)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"direction": [0, 0, -1.1]}, "unit vector"),
        ({"direction": [0, float("nan"), -1]}, "finite"),
        ({"compliant_axes": [[0, 0.1, 0.995]]}, "not orthogonal to direction"),
        ({"compliant_axes": [[1, 0, 0], [0.1, 0.995, 0]]}, "not orthogonal to each other"),
        ({"compliant_axes": [[1, 0, 0], [0, 1, 0], [0, 1, 0]]}, "at most 2"),
        ({"schema_version": "9"}, "unknown schema_version"),
        ({"surprise": 1}, "Extra inputs"),
    ],
)
def test_record_rejects(changes, message):
    with pytest.raises(ValidationError, match=message):
        PrimitiveRecord.model_validate(RECORD | changes)


def test_params_defaults_are_the_papers():
    params = LearningParams()
    assert (params.alpha_deg, params.sigma_rad2, params.window_s, params.grid_deg) == (
        20.0,
        0.03,
        0.2,
        1.0,
    )


@pytest.mark.parametrize(
    "changes",
    [
        {"alpha_deg": float("nan")},
        {"alpha_deg": 0},
        {"sigma_rad2": -1},
        {"grid_deg": 100},
        {"grid_deg": 0.02},  # 81 million cells: 2.9 GB (the largest grid is at 0.1)
        {"x": 1},
    ],
)
def test_params_reject(changes):
    with pytest.raises(ValidationError):
        LearningParams.model_validate(changes)
