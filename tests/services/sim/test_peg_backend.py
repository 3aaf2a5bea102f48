"""The peg cell as the 6-D executor's backend, in real MuJoCo.

The backend's conventions against physics (a force through the tip commanded about the
tool origin does not turn the peg; the reading at rest is the contact wrench), then a
hand-made version-2 record run through :func:`services.cell_run.reproduce_peg`: compliant
about both horizontal axes it seats a peg that starts tilted; holding its orientation
stiff (what a version-1 executor does) it jams from a 10-degree tilt.
"""

import math

import numpy as np
import pytest

from cprim.schemas import ExecutionParams
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationalPart
from cprim.services.cell_run import reproduce_peg
from cprim.services.executor.errors import InvalidRecordError
from cprim.services.executor.results import SEATED_ANGLE_DEG, SEATED_RADIUS_M
from cprim.services.executor.run6d import run_local_6d
from cprim.services.robotbus import pose_law
from cprim.services.sim.peg import PegCell, PegCellParams
from cprim.services.sim.peg_backend import PegBackend, open_peg_backend
from cprim.services.sim.peg_scenes import CHAMFER_M, HOLE_DEPTH_M, build_peg_scene

TIP = (0.0, 0.0, -0.06)
ABOVE_M = HOLE_DEPTH_M + CHAMFER_M + 0.01


def record(rotational_axes):
    """Straight down, stiff in translation; the orientation held, compliant about the axes."""
    return PrimitiveRecordV2(
        frame_id="base",
        direction=(0.0, 0.0, -1.0),
        compliant_axes=[],
        execution=ExecutionParams(speed_m_s=0.02, travel_m=0.04, time_limit_s=6.0),
        rotation=RotationalPart(
            reference_point_m=TIP, direction=None, compliant_axes=list(rotational_axes)
        ),
    )


def tilted_start(backend, offset_m, tilt_deg, axis):
    quat = pose_law.exp(math.radians(tilt_deg) * np.asarray(axis, dtype=float))
    tip = np.array([offset_m[0], offset_m[1], ABOVE_M])
    return backend.pose_of_tip(tip, quat)


def test_a_force_through_the_centre_of_mass_commanded_about_the_origin_does_not_turn_it():
    # The command is (F, torque about the tool origin); through the hand and peg's centre
    # of mass c that torque is (c - origin) x F, and the free body only translates.
    backend = open_peg_backend("peg-chamfer")
    quat = pose_law.exp(math.radians(20.0) * np.array([0.0, 1.0, 0.0]))
    force = np.array([0.5, -0.3, 1.0])
    hand = backend.cell.model.body("hand").id
    for through_com, spin in ((True, 0.0), (False, None)):
        backend.reset(*backend.pose_of_tip([0.0, 0.0, 0.2], quat))  # far above the work
        for _ in range(200):
            state = backend.read_state()
            lever = backend.cell.data.subtree_com[hand] - state.position_m
            backend.command(force, np.cross(lever, force) if through_com else np.zeros(3))
            backend.step()
        state = backend.read_state()
        assert np.linalg.norm(state.velocity_m_s) > 0.1  # 0.2 s at 2.5 m/s^2
        if spin is not None:
            assert np.linalg.norm(state.angular_velocity_rad_s) < 1e-9
        else:  # the same force without its torque about the origin turns it
            assert np.linalg.norm(state.angular_velocity_rad_s) > 0.1


def test_the_state_is_the_sensor_s_and_the_start_rests_on_the_work():
    backend = open_peg_backend("peg-chamfer")
    pose = backend.starts([tilted_start(backend, (0.003, 0.0), 8.0, (0, 1, 0))], count=0, seed=0)
    backend.reset(*pose[0])
    state = backend.read_state()
    np.testing.assert_allclose(state.position_m, backend.cell.sensor_m)
    tip = backend.tip_of(state.position_m, state.orientation_xyzw)
    np.testing.assert_allclose(tip, backend.cell.tip_m, atol=1e-12)
    assert backend.distance_to_goal_m(*pose[0]) > 0.02  # on the chamfer, not in the hole
    assert backend.angle_to_goal_deg(state.orientation_xyzw) == pytest.approx(8.0, abs=1e-6)
    assert backend.mass_kg == pytest.approx(0.5)
    assert backend.has_goal


def test_compliant_about_both_horizontal_axes_the_peg_seats_from_a_tilted_start():
    backend = open_peg_backend("peg-chamfer")
    start = tilted_start(backend, (0.003, -0.002), 8.0, (0.6, 0.8, 0.0))
    [result] = reproduce_peg(
        record([(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]), "peg-chamfer", starts=[start]
    )
    assert result.success, result.as_dict()
    assert result.distance_to_goal_m < SEATED_RADIUS_M
    assert result.angle_to_goal_deg < SEATED_ANGLE_DEG
    assert result.peak_torque_nm < 1.0  # the torque limit never fired
    assert result.scene == "peg-chamfer"


def test_held_stiff_the_peg_jams_from_a_10_degree_tilt():
    # About a stiff rotational axis (10 N m/rad) the walls must straighten the peg with a
    # torque of 10 N m/rad x 0.17 rad = 1.7 N m about the tip; their push on its side at
    # most 30 mm up, capped at 10 N, gives 0.3 N m: the peg stops in the hole's mouth.
    backend = open_peg_backend("peg-chamfer")
    start = tilted_start(backend, (0.003, -0.002), 10.0, (0.6, 0.8, 0.0))
    [result] = reproduce_peg(record([]), "peg-chamfer", starts=[start])
    assert not result.success
    assert result.distance_to_goal_m > 0.005  # stuck well above the seat
    assert result.angle_to_goal_deg > 3.0


def test_the_teacher_s_light_hand_is_refused_by_the_record_check():
    # A person's hand adds no inertia: the peg alone (2.5e-6 kg m^2 about its axis) cannot
    # take 10 N m/rad in an explicit 1 kHz loop; the robot's wrist can.
    scene = build_peg_scene("peg-chamfer")
    assert reproduce_peg(record([]), scene, count=0) == []  # the robot's hand: checked, fine
    light = PegBackend(PegCell(scene, PegCellParams()))
    with pytest.raises(InvalidRecordError, match="too stiff"):
        run_local_6d(record([]), light, starts=[])
