"""Reproduction on the MuJoCo cell, and the checks a record passes before any motion."""

import json
import math
import re

import numpy as np
import pytest
from executor_helpers import sim_learn

from cprim.schemas import ExecutionParams, PrimitiveRecord
from cprim.services.cell_run import reproduce
from cprim.services.errors import StartOffSurfaceError, UnknownSceneError
from cprim.services.executor.control import StopReason
from cprim.services.executor.errors import InvalidRecordError
from cprim.services.executor.records import check_record, load_record, with_axes
from cprim.services.executor.results import SUCCESS_RADIUS_M, summarize
from cprim.services.sim.params import CellParams
from cprim.services.sim.scenes import build_scene


def test_two_axes_reach_the_bottom_of_a_shifted_funnel(funnel_record):
    results = reproduce(funnel_record, "funnel-shifted", count=6, seed=2)
    assert all(r.success for r in results), [r.as_dict() for r in results]
    for r in results:
        assert r.stop_reason is StopReason.STALL
        assert r.distance_to_goal_m < 0.5e-3
        assert r.peak_force_n <= funnel_record.execution.force_limit_n
        assert np.linalg.norm(r.start_m - r.final_m) > 0.02  # it really travelled


def test_two_axes_reach_the_bottom_of_a_tilted_funnel(funnel_record):
    results = reproduce(funnel_record, "funnel-tilted", count=4, seed=3)
    assert summarize(results).n_success == 4
    assert max(r.distance_to_goal_m for r in results) < 0.5e-3


def test_zero_axes_do_not_reach_the_bottom_under_the_force_cap(funnel_record):
    results = reproduce(funnel_record, "funnel-shifted", count=6, seed=2, axes=0)
    assert not any(r.success for r in results)
    limit = funnel_record.execution.force_limit_n
    for r in results:
        assert r.distance_to_goal_m > 5 * SUCCESS_RADIUS_M
        assert r.peak_force_n <= limit
        assert r.held_periods > 0  # the set-point waited at its cap


def test_reproduction_is_deterministic(funnel_record):
    first = reproduce(funnel_record, "funnel-curved", count=2, seed=7)
    again = reproduce(funnel_record, "funnel-curved", count=2, seed=7)
    assert [r.as_dict() for r in first] == [r.as_dict() for r in again]
    other = reproduce(funnel_record, "funnel-curved", count=2, seed=8)
    assert first[0].start_m.tolist() != other[0].start_m.tolist()


def test_chosen_starts_and_trace(funnel_record):
    scene = build_scene("funnel")
    start = scene.tool_centre_m([0.0, -0.04, 0.04])
    (result,) = reproduce(funnel_record, scene, starts_m=[start], trace_period_s=0.01)
    assert result.success
    np.testing.assert_allclose(result.start_m, start)
    assert result.trace is not None
    z = result.trace.position_m[:, 2]
    assert z[0] > z[-1]


def test_a_groove_primitive_reproduces_in_the_groove():
    record = sim_learn("groove")
    assert record.n_compliant_axes == 1
    summary = summarize(reproduce(record, "groove", count=4, seed=1))
    assert summary.n_success == 4
    assert summary.median_distance_m < 1e-3


def test_a_free_space_primitive_ends_by_travel():
    record = PrimitiveRecord(frame_id="base", direction=(0.0, 0.0, -1.0), compliant_axes=[])
    (result,) = reproduce(record, "free", count=1)
    assert result.stop_reason is StopReason.TRAVEL
    assert result.success
    assert math.isnan(result.distance_to_goal_m)


def test_bad_starts_and_scenes_are_rejected(funnel_record):
    with pytest.raises(StartOffSurfaceError):
        reproduce(funnel_record, "funnel", starts_m=[[0.0, 0.0, 0.1]])
    with pytest.raises(UnknownSceneError, match="known scenes"):
        reproduce(funnel_record, "bowl")


def test_axes_override(funnel_record):
    assert with_axes(funnel_record, 0).compliant_axes == []
    one = with_axes(funnel_record, 1)
    assert one.compliant_axes[0] == pytest.approx(funnel_record.compliant_axes[0])
    down = PrimitiveRecord(frame_id="base", direction=(0.0, 0.0, -1.0), compliant_axes=[])
    two = with_axes(down, 2)
    assert len(two.compliant_axes) == 2  # completed around the direction, validated
    with pytest.raises(InvalidRecordError, match="axes override 3"):
        with_axes(down, 3)


@pytest.mark.parametrize(
    ("frame_id", "execution", "period_s", "needle"),
    [
        ("world", {}, 0.001, "frame_id 'world'"),
        ("base", {"compliant_stiffness_n_m": 600.0}, 0.001, "compliant_stiffness_n_m=600"),
        ("base", {"speed_m_s": 0.5}, 0.001, "speed_m_s=0.5"),
        ("base", {"stiffness_n_m": 1e6}, 0.001, "stiffness_n_m=1e+06 is too stiff"),
        ("base", {"damping_ratio": 9.0}, 0.004, "damping_ratio=9"),
        ("base", {"stall_speed_m_s": 0.05}, 0.001, "stall_speed_m_s=0.05"),
    ],
)
def test_check_record_rejects_what_cannot_run(frame_id, execution, period_s, needle):
    record = PrimitiveRecord(
        frame_id=frame_id,
        direction=(0.0, 0.0, -1.0),
        compliant_axes=[(1.0, 0.0, 0.0)],
        execution=ExecutionParams(**execution),
    )
    with pytest.raises(InvalidRecordError, match=re.escape(needle)):
        check_record(record, frame_id="base", mass_kg=0.5, period_s=period_s)
    with pytest.raises(InvalidRecordError, match=re.escape(needle)):  # before any motion
        reproduce(record, "funnel", count=1, cell_params=CellParams(timestep_s=period_s))


def test_load_record(tmp_path, funnel_record):
    good = tmp_path / "good.json"
    good.write_text(funnel_record.model_dump_json())
    assert load_record(good) == funnel_record
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InvalidRecordError, match=r"bad\.json: not JSON"):
        load_record(bad)
    data = json.loads(funnel_record.model_dump_json())
    data["compliant_axes"] = [[0.0, 0.6, -0.8]]
    skew = tmp_path / "skew.json"
    skew.write_text(json.dumps(data))
    with pytest.raises(InvalidRecordError, match=r"skew\.json.*not orthogonal to direction"):
        load_record(skew)
    with pytest.raises(InvalidRecordError, match="no such file"):
        load_record(tmp_path / "missing.json")
