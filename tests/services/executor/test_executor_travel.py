"""The travel rule (services.executor.travel): its logic alone, then on the MuJoCo cell.

The logic is checked with plain numbers; everything else runs the real cell: starts at the
funnel's rim and at the top of both groove walls, a start the learned bound used to stop
short, a direction 5 degrees off, free space, a wall pushed into, a wall slid along.
"""

import math

import numpy as np
import pytest
from executor_helpers import sim_learn
from hypothesis import given
from hypothesis import strategies as st

from cprim.schemas import ExecutionParams, PrimitiveRecord
from cprim.services.cell_run import reproduce
from cprim.services.executor.control import StopReason
from cprim.services.executor.results import NORMAL_STOPS, SUCCESS_RADIUS_M
from cprim.services.executor.travel import TravelRule
from cprim.services.sim.plates import Pose, rotation_about
from cprim.services.sim.scene import envelope_point
from cprim.services.sim.scenes import (
    FUNNEL_RIM_M,
    GROOVE_SLANT_M,
    GROOVE_WALL_DEG,
    build_scene,
)

DOWN = (0.0, 0.0, -1.0)
#: The top of a groove wall, distance from the groove's line, metres.
GROOVE_TOP_M = GROOVE_SLANT_M * math.cos(math.radians(GROOVE_WALL_DEG))
START = (0.0, 0.0, 0.0)


def execution(**values) -> ExecutionParams:
    base = {"travel_m": 0.1, "travel_margin": 0.25, "stall_speed_m_s": 0.003}
    return ExecutionParams(**{**base, **values})


# --- the rule's logic ---------------------------------------------------------------------


def test_bound_and_cap():
    rule = TravelRule(execution(), DOWN)
    assert rule.bound_m == pytest.approx(0.125)
    assert rule.cap_m == pytest.approx(0.2)  # contact_travel_margin 1 by default
    assert TravelRule(execution(contact_travel_margin=3.0), DOWN).cap_m == pytest.approx(0.4)
    # A cap below the learned bound is the bound; without a stall rule there is no cap.
    assert TravelRule(execution(contact_travel_margin=0.1), DOWN).cap_m == pytest.approx(0.125)
    assert TravelRule(execution(stall_speed_m_s=0.0), DOWN).cap_m == pytest.approx(0.125)


def test_an_old_record_gets_the_default_cap():
    old = {"travel_m": 0.05, "travel_margin": 0.25, "stall_speed_m_s": 0.003}
    params = ExecutionParams.model_validate(old)
    assert params.contact_travel_margin == 1.0


def test_within_the_bound_only_speed_counts():
    rule = TravelRule(execution(), DOWN)
    inside = (0.0, 0.0, -0.12)
    assert rule.check(START, inside, (0.0, 0.0, -0.03)) == (False, False)
    assert rule.check(START, inside, (0.02, 0.0, 0.0)) == (False, False)  # sideways: moving
    assert rule.check(START, inside, (0.0, 0.0, -0.001)) == (False, True)


def test_past_the_bound():
    rule = TravelRule(execution(), DOWN)
    past = (0.09, 0.0, -0.09)  # 12.7 cm: past the 12.5 cm bound, under the 20 cm cap
    # Along the direction with nothing deflecting it: free space, the run ends.
    assert rule.check(START, past, (0.0, 0.0, -0.03)) == (True, False)
    assert rule.check(START, past, (0.002, 0.0, -0.03)) == (True, False)  # across < stall
    # Down a 45-degree wall: guided progress goes on.
    assert rule.check(START, past, (-0.02, 0.0, -0.02)) == (False, False)
    # Sideways or backwards: no progress, slow for the stall rule (which ends it).
    assert rule.check(START, past, (0.03, 0.0, 0.0)) == (False, True)
    assert rule.check(START, past, (0.0, 0.0, 0.02)) == (False, True)
    # At rest against the workpiece: slow.
    assert rule.check(START, past, (0.0, 0.0, 0.0)) == (False, True)
    # At the hard cap it ends whatever the motion.
    assert rule.check(START, (0.15, 0.0, -0.15), (-0.02, 0.0, -0.02)) == (True, False)


def test_without_a_stall_rule_the_bound_ends_the_run():
    rule = TravelRule(execution(stall_speed_m_s=0.0), DOWN)
    assert rule.check(START, (0.09, 0.0, -0.09), (-0.02, 0.0, -0.02)) == (True, False)


unit = st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)


@given(direction=unit, across=unit, progress=st.floats(0.004, 0.1), deflect=st.floats(0.004, 0.1))
def test_guided_progress_goes_on_in_any_frame(direction, across, progress, deflect):
    d = np.array(direction) / np.linalg.norm(direction)
    side = np.cross(d, across)
    if np.linalg.norm(side) < 0.1:
        return
    side /= np.linalg.norm(side)
    rule = TravelRule(execution(), d)
    position = tuple(0.15 * (d + 0.1 * side))  # past the bound, under the cap
    guided = tuple(progress * d + deflect * side)
    free = tuple(progress * d + 0.5e-3 * side)
    sideways = tuple(-0.5e-3 * d + deflect * side)
    assert rule.check(START, position, guided) == (False, False)
    assert rule.check(START, position, free) == (True, False)
    assert rule.check(START, position, sideways) == (False, True)


# --- on the cell ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def groove_record():
    record = sim_learn("groove")
    assert record.n_compliant_axes == 1
    return record


def funnel_starts(scene_name: str, radius_m: float, azimuths_deg) -> np.ndarray:
    """Tool centres on a funnel's wall at ``radius_m`` from its axis (its local frame)."""
    scene = build_scene(scene_name)
    rotation = scene.pose.rotation.T
    local_plates = [
        plate.placed(Pose(rotation, -rotation @ scene.pose.translation_m)) for plate in scene.plates
    ]
    return np.array(
        [
            scene.tool_centre_m(
                scene.pose.point(
                    envelope_point(local_plates, radius_m * math.cos(a), radius_m * math.sin(a))
                )
            )
            for a in np.radians(azimuths_deg)
        ]
    )


def groove_top_starts() -> np.ndarray:
    scene = build_scene("groove")
    y = GROOVE_TOP_M - 1e-4
    return np.array(
        [scene.tool_centre_m([x, side * y, y]) for side in (1.0, -1.0) for x in (-0.01, 0.01)]
    )


def assert_all_succeed(results, record):
    # Success: a normal stop within 2 mm of the goal. Which normal stop is not asserted: a
    # tool settling at the bottom may sink straight along the direction for a period past
    # the bound (a travel stop there, at the goal), and that is decided by rounding.
    for r in results:
        assert r.success, r.as_dict()
        assert r.stop_reason in NORMAL_STOPS, r.as_dict()
        assert r.distance_to_goal_m < SUCCESS_RADIUS_M
        assert r.peak_force_n <= record.execution.force_limit_n


@pytest.mark.parametrize("scene", ["funnel", "funnel-tilted", "funnel-curved"])
def test_from_the_rim_of_the_funnel(funnel_record, scene):
    # Faces at multiples of 30 degrees, their edges between: both, all round.
    starts = funnel_starts(scene, FUNNEL_RIM_M, np.arange(0.0, 360.0, 45.0))
    results = reproduce(funnel_record, scene, starts_m=starts)
    assert_all_succeed(results, funnel_record)
    bound = funnel_record.execution.travel_m * (1 + funnel_record.execution.travel_margin)
    travelled = [np.linalg.norm(r.final_m - r.start_m) for r in results]
    assert min(travelled) > bound  # farther than the learned bound would have let it go


def test_from_the_top_of_each_groove_wall(groove_record):
    results = reproduce(groove_record, "groove", starts_m=groove_top_starts())
    assert_all_succeed(results, groove_record)
    assert {float(np.sign(r.start_m[1])) for r in results} == {-1.0, 1.0}


def test_the_start_the_learned_bound_stopped_short_now_succeeds(funnel_record):
    starts = funnel_starts("funnel", 0.078, np.arange(0.0, 360.0, 45.0))
    old_rule = funnel_record.model_copy(
        update={
            "execution": funnel_record.execution.model_copy(
                update={"contact_travel_margin": funnel_record.execution.travel_margin}
            )
        }
    )
    before = reproduce(old_rule, "funnel", starts_m=starts)
    after = reproduce(funnel_record, "funnel", starts_m=starts)
    assert not any(r.success for r in before)
    assert {r.stop_reason for r in before} == {StopReason.TRAVEL}
    assert min(r.distance_to_goal_m for r in before) > SUCCESS_RADIUS_M
    assert_all_succeed(after, funnel_record)


def tilted(record: PrimitiveRecord, tilt_deg: float, azimuth_deg: float) -> PrimitiveRecord:
    """``record`` with its direction and axes turned ``tilt_deg`` towards ``azimuth_deg``."""
    d = np.array(record.direction)
    first = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    first /= np.linalg.norm(first)
    azimuth = math.radians(azimuth_deg)
    towards = math.cos(azimuth) * first + math.sin(azimuth) * np.cross(d, first)
    rotation = rotation_about(np.cross(d, towards), math.radians(tilt_deg))
    data = record.model_dump()
    data["direction"] = tuple(rotation @ d)
    data["compliant_axes"] = [tuple(rotation @ np.array(a)) for a in record.compliant_axes]
    turned = PrimitiveRecord.model_validate(data)
    angle = math.degrees(math.acos(np.clip(np.dot(turned.direction, d), -1.0, 1.0)))
    assert angle == pytest.approx(tilt_deg, abs=1e-6)
    return turned


@pytest.mark.parametrize("azimuth_deg", [0.0, 90.0, 180.0, 270.0])
def test_a_direction_5_degrees_off_still_succeeds_from_the_rim(funnel_record, azimuth_deg):
    record = tilted(funnel_record, 5.0, azimuth_deg)
    starts = funnel_starts("funnel", FUNNEL_RIM_M, np.arange(0.0, 360.0, 90.0))
    assert_all_succeed(reproduce(record, "funnel", starts_m=starts), record)


@pytest.mark.parametrize("azimuth_deg", [0.0, 90.0, 180.0, 270.0])
def test_a_direction_5_degrees_off_still_succeeds_from_the_groove_tops(groove_record, azimuth_deg):
    record = tilted(groove_record, 5.0, azimuth_deg)
    results = reproduce(record, "groove", starts_m=groove_top_starts())
    for r in results:
        assert r.success, r.as_dict()


def test_free_space_still_ends_at_the_learned_bound(funnel_record):
    (result,) = reproduce(funnel_record, "free", starts_m=[[0.0, 0.0, 0.0]])
    assert result.stop_reason is StopReason.TRAVEL
    execution = funnel_record.execution
    bound = execution.travel_m * (1 + execution.travel_margin)
    travelled = float(np.linalg.norm(result.final_m - result.start_m))
    assert bound <= travelled < bound + 0.001  # at the bound, far from the 2x cap
    assert result.peak_force_n == 0.0


def into_the_wall(travel_m: float) -> PrimitiveRecord:
    """Straight into the wall y = 0, limp along it."""
    return PrimitiveRecord(
        frame_id="base",
        direction=(0.0, 1.0, 0.0),
        compliant_axes=[(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)],
        execution=ExecutionParams(travel_m=travel_m, stall_time_s=0.5),
    )


def test_pushing_into_a_wall_without_progress_stalls():
    (result,) = reproduce(into_the_wall(0.1), "wall", starts_m=[[-0.05, -0.005, 0.0]])
    assert result.stop_reason is StopReason.STALL, result.as_dict()
    assert np.linalg.norm(result.final_m - result.start_m) < 0.001  # it sank in, no more
    assert result.peak_force_n > 2.0  # it pushed
    assert result.duration_s == pytest.approx(0.5, abs=0.01)


def test_pushing_into_a_wall_past_a_tiny_learned_travel_ends_at_the_cap():
    # The tool sinks about 0.46 mm into the soft contact at about 1 mm/s (slower than the
    # stall speed: no progress); a learned travel of 0.1 mm is passed, and the hard cap,
    # 0.2 mm, ends the run before the stall rule's 0.5 s are up.
    record = into_the_wall(1e-4)
    (result,) = reproduce(record, "wall", starts_m=[[-0.05, -0.005, 0.0]])
    assert result.stop_reason is StopReason.TRAVEL, result.as_dict()
    travelled = float(np.linalg.norm(result.final_m - result.start_m))
    assert 2e-4 <= travelled < 2.1e-4
    assert result.duration_s < 0.5


def test_sliding_along_a_wall_ends_at_the_hard_cap():
    # 40 degrees into the wall y = 0, limp across: the tool slides along +x in contact,
    # progressing all the way (the plate is 20 cm long); the cap, not the bound, ends it.
    direction = np.array([math.cos(math.radians(40.0)), math.sin(math.radians(40.0)), 0.0])
    across = np.cross(direction, [0.0, 0.0, 1.0])
    record = PrimitiveRecord(
        frame_id="base",
        direction=tuple(direction),
        compliant_axes=[tuple(across / np.linalg.norm(across))],
        execution=ExecutionParams(travel_m=0.03, speed_m_s=0.03),
    )
    (result,) = reproduce(record, "wall", starts_m=[[-0.07, -0.005, 0.0]])
    assert result.stop_reason is StopReason.TRAVEL, result.as_dict()
    travelled = float(np.linalg.norm(result.final_m - result.start_m))
    assert 0.06 <= travelled < 0.061  # 2 x 3 cm
    assert result.final_m[0] > result.start_m[0] + 0.05
    assert abs(result.final_m[1] + 0.005) < 0.001  # still on the wall
