"""The 6-D loop and its results, as pure logic: a rigid body in numpy as the backend.

The fake backend is a free body (a point mass and an isotropic inertia, both at the tool
origin) with no contact: it integrates the commanded wrench semi-implicitly. It shows what
the loop owes its controller (the state referred to the reference point, the commanded
torque moved back to the tool origin), what ``run_local_6d`` refuses before any motion,
and the seated rule.
"""

import math

import numpy as np
import pytest

from cprim.schemas import ExecutionParams
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationalExecution, RotationalPart
from cprim.services.executor.backend6d import execute_6d
from cprim.services.executor.control6d import PoseState
from cprim.services.executor.errors import InvalidRecordError
from cprim.services.executor.options import StopReason
from cprim.services.executor.results import (
    NORMAL_STOPS,
    SEATED_ANGLE_DEG,
    SEATED_RADIUS_M,
    RunResult,
    judge_6d,
)
from cprim.services.executor.run6d import run_local_6d
from cprim.services.robotbus import pose_law

POINT = (0.0, 0.0, -0.06)
TILT = pose_law.exp(math.radians(30.0) * np.array([1.0, 0.0, 0.0]))


class Body:
    """A free rigid body driven at the tool origin; no contact, so no measured wrench."""

    def __init__(self, *, mass_kg=0.5, inertia_kg_m2=2e-3, period_s=0.001, frame_id="base"):
        self.mass_kg, self.inertia_kg_m2, self.period_s = mass_kg, inertia_kg_m2, period_s
        self.frame_id, self.scene, self.has_goal = frame_id, "free", True
        self.resets = 0
        self.commands = []
        self.reset(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))

    def reset(self, position_m, orientation_xyzw):
        self.resets += 1
        self.time_s = 0.0
        self.position_m = np.array(position_m, dtype=float)
        self.orientation_xyzw = np.array(orientation_xyzw, dtype=float)
        self.velocity_m_s = np.zeros(3)
        self.angular_velocity_rad_s = np.zeros(3)
        self.force_n = np.zeros(3)
        self.torque_nm = np.zeros(3)

    def read_state(self):
        return self

    def command(self, force_n, torque_nm):
        self.commands.append((np.array(force_n), np.array(torque_nm)))

    def step(self):
        # The wrench acts at the tool origin: translate and turn it there (fine for checks).
        force, torque = self.commands[-1]
        dt = self.period_s
        self.velocity_m_s = self.velocity_m_s + force / self.mass_kg * dt
        self.angular_velocity_rad_s = self.angular_velocity_rad_s + torque / self.inertia_kg_m2 * dt
        self.position_m = self.position_m + self.velocity_m_s * dt
        turn = pose_law.exp(self.angular_velocity_rad_s * dt)
        self.orientation_xyzw = pose_law.multiply(turn, self.orientation_xyzw)
        self.time_s += dt

    def starts(self, poses, *, count, seed):
        return list(poses)

    def check(self):
        pass

    def distance_to_goal_m(self, position_m, orientation_xyzw):
        return float(np.linalg.norm(position_m))

    def angle_to_goal_deg(self, orientation_xyzw):
        return math.degrees(pose_law.angle_between(orientation_xyzw, np.array([0, 0, 0, 1.0])))


class Fixed:
    """A controller that asks for one wrench at the reference point and keeps what it saw."""

    reference_point_m = POINT
    time_limit_s = 0.01

    def __init__(self, wrench):
        self.wrench = np.asarray(wrench, dtype=float)
        self.seen: list[PoseState] = []
        self.stop_reason = None
        self.peak_force_n = self.peak_torque_nm = 0.0
        self.held_periods = 0

    def start(self, time_s, position_m, orientation_xyzw):
        self.started = (np.array(position_m), np.array(orientation_xyzw))

    def update(self, time_s, state):
        self.seen.append(state)
        if len(self.seen) > 3:
            self.stop_reason = StopReason.STALL
            return np.zeros(6)
        return self.wrench


def record(rotational_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), **rotation):
    return PrimitiveRecordV2(
        frame_id="base",
        direction=(0.0, 0.0, -1.0),
        compliant_axes=[],
        execution=ExecutionParams(speed_m_s=0.02, travel_m=0.01, time_limit_s=2.0),
        rotation=RotationalPart(
            reference_point_m=POINT,
            direction=None,
            compliant_axes=list(rotational_axes),
            execution=RotationalExecution(**rotation),
        ),
    )


def test_the_loop_refers_the_state_to_the_point_and_the_torque_back_to_the_origin():
    body = Body()
    body.reset(np.array([0.1, 0.0, 0.2]), TILT)
    force = np.array([1.0, -2.0, 0.5])
    controller = Fixed(np.concatenate([force, [0.0, 0.0, 0.0]]))
    run = execute_6d(body, controller)
    lever = pose_law.rotate(TILT, POINT)  # the point from the tool origin, base frame
    np.testing.assert_allclose(controller.started[0], np.array([0.1, 0.0, 0.2]) + lever)
    np.testing.assert_allclose(controller.seen[0].position_m, np.array([0.1, 0.0, 0.2]) + lever)
    # A pure force at the point is a force and a torque lever x F about the tool origin.
    commanded_force, commanded_torque = body.commands[0]
    np.testing.assert_allclose(commanded_force, force)
    np.testing.assert_allclose(commanded_torque, np.cross(lever, force))
    assert np.linalg.norm(np.cross(lever, force)) > 0.05  # the check can fail
    # Stopped: a zero wrench last, the stop reason and the poses of the tool origin.
    np.testing.assert_allclose(np.concatenate(body.commands[-1]), np.zeros(6))
    assert run.stop_reason is StopReason.STALL
    assert run.periods == 3
    np.testing.assert_allclose(run.start_xyzw, TILT)


def test_a_record_without_rotation_or_too_stiff_for_the_inertia_is_refused_before_moving():
    body = Body()
    flat = record().model_copy(update={"rotation": None})
    with pytest.raises(InvalidRecordError, match="no rotational part"):
        run_local_6d(flat, body, starts=[(np.zeros(3), np.array([0, 0, 0, 1.0]))])
    light = Body(inertia_kg_m2=2.5e-6)  # a 5 mm peg alone about its own axis
    with pytest.raises(InvalidRecordError, match="stiffness_nm_rad=10 is too stiff"):
        run_local_6d(record(), light, starts=[(np.zeros(3), np.array([0, 0, 0, 1.0]))])
    assert body.resets == 1  # the constructor's own reset only
    assert light.resets == 1


def test_a_held_orientation_stays_at_the_start_and_the_run_is_judged_by_its_angle():
    # The body starts turned 30 degrees about x; the record holds the start orientation
    # (a held set-point is the start, not the goal): it travels down 12.5 mm, still turned.
    body = Body()
    start = (np.array([0.0, 0.0, 0.0]), TILT)
    [result] = run_local_6d(record(rotational_axes=()), body, starts=[start])
    assert result.stop_reason is StopReason.TRAVEL
    assert result.angle_to_goal_deg == pytest.approx(30.0, abs=0.5)
    assert not result.success  # 30 degrees from the goal orientation
    assert result.peak_torque_nm == 0.0  # nothing touched it
    row = result.as_dict()
    assert row["angle_to_goal_deg"] == pytest.approx(result.angle_to_goal_deg)
    assert row["peak_torque_nm"] == 0.0


def test_seated_is_a_normal_stop_within_1_mm_and_1_degree():
    assert StopReason.TURN in NORMAL_STOPS
    inside = (0.9 * SEATED_RADIUS_M, 0.9 * SEATED_ANGLE_DEG)
    for stop in (StopReason.STALL, StopReason.TRAVEL, StopReason.TURN):
        assert judge_6d(stop, *inside, has_goal=True)
    assert not judge_6d(StopReason.TORQUE_LIMIT, *inside, has_goal=True)
    assert not judge_6d(StopReason.STALL, 1.1 * SEATED_RADIUS_M, 0.5, has_goal=True)
    assert not judge_6d(StopReason.STALL, 0.0005, 1.1 * SEATED_ANGLE_DEG, has_goal=True)
    # Without a goal the position rule alone: the travel rule.
    assert judge_6d(StopReason.TRAVEL, math.nan, math.nan, has_goal=False)
    assert not judge_6d(StopReason.STALL, math.nan, math.nan, has_goal=False)


def test_a_3d_result_keeps_its_dict():
    result = RunResult(
        index=0,
        start_m=np.zeros(3),
        final_m=np.zeros(3),
        success=True,
        distance_to_goal_m=0.001,
        peak_force_n=1.0,
        duration_s=1.0,
        stop_reason=StopReason.STALL,
        held_periods=0,
    )
    assert "angle_to_goal_deg" not in result.as_dict()
    assert "peak_torque_nm" not in result.as_dict()
