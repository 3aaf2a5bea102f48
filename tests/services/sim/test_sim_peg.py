"""The cell with orientation: a rigid peg in real MuJoCo, its wrist sensor, its scenes.

Physics sanity (the peg seats from a tilt; the sensor's wrench is the contact forces moved
to it), then each scene demonstrated through the MCAP files and learned with ``learn_6d``
about the tip, against what the physics says it must give.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cprim.pipeline.learn_6d import learn_6d
from cprim.pipeline.logs import read_demonstration
from cprim.services.errors import InvalidArgumentError, SimulationError
from cprim.services.sim.peg import PegCell
from cprim.services.sim.peg_scenes import build_peg_scene
from cprim.services.sim.peg_session import rotation_params_for
from cprim.services.sim.session import record_demonstrations

DOWN = np.array([0.0, 0.0, -1.0])


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two lines (sign ignored), degrees."""
    cosine = abs(float(a @ b)) / float(np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(min(1.0, cosine)))


def _grip(cell: PegCell, start: Rotation, bend: float = 0.3, twist: float = 0.15) -> np.ndarray:
    """The grip's torque holding ``start`` (as the teacher's: softer about the peg's axis)."""
    turn = (Rotation.from_quat(cell.orientation_xyzw) * start.inv()).as_rotvec()
    about_axis = float(turn @ cell.axis) * cell.axis
    return -(bend * (turn - about_axis) + twist * about_axis)


def _push_down(cell: PegCell, seconds: float, push_n: float = 7.0) -> Rotation:
    """Push along -z at the tip for ``seconds``, the grip holding the start; return it."""
    start = Rotation.from_quat(cell.orientation_xyzw)
    cell.set_damping(push_n / 0.01, 0.03)
    for _ in range(round(seconds / cell.timestep_s)):
        cell.apply_wrench(push_n * DOWN, _grip(cell, start))
        cell.step()
    cell.check()
    return start


def test_the_round_peg_seats_when_pushed_down_along_its_axis_from_a_small_tilt() -> None:
    scene = build_peg_scene("peg-chamfer")
    cell = PegCell(scene)
    tilt = Rotation.from_rotvec(math.radians(4.0) * np.array([0.0, 1.0, 0.0])).as_quat()
    tip = cell.lowered(np.array([0.002, 0.0, 0.05]), tilt)
    assert scene.goal_distance_m(tip) > 0.02
    _push_down(cell, 4.0)
    # Seated: the tip's hemisphere on the bottom (soft contact: within 0.2 mm), and the
    # walls straightened the peg to within the clearance's play (2 c / depth = 0.66 deg).
    assert scene.goal_distance_m(cell.tip_m) < 0.001
    assert scene.tilt_deg(cell.orientation_xyzw) < 1.0
    assert cell.data.ncon > 0


@pytest.mark.parametrize("scene_name", ["peg-chamfer", "peg-square"])
def test_the_sensor_wrench_is_the_contact_forces_moved_to_the_sensor(scene_name: str) -> None:
    scene = build_peg_scene(scene_name)
    cell = PegCell(scene)
    tip, quat = scene.spread(1)
    cell.lowered(tip, quat)
    force, torque = cell.sensor_wrench()
    assert np.abs(force).max() < 1e-9  # at rest in free space: the weight is compensated
    assert np.abs(torque).max() < 1e-9
    start = _push_down(cell, 6.0)  # seated, pressed into the walls (tilt, yaw) by the grip
    # Averaged over 0.1 s, as the sensor's box filter: the peg's inertia (m a) averages
    # to its momentum change, while single steps of stick-slip show it (up to 0.1 N).
    sensed = np.zeros(6)
    contact = np.zeros(6)
    about_tip = np.zeros(3)
    steps = 100
    for _ in range(steps):
        cell.apply_wrench(7.0 * DOWN, _grip(cell, start))
        tip_before = cell.tip_m.copy()  # the state the step's sensors and contacts are of
        cell.step()
        sensed_f, sensed_t = cell.sensor_wrench()
        contact_f, contact_t = cell.contact_wrench()
        sensed += np.concatenate([sensed_f, sensed_t])
        contact += np.concatenate([contact_f, contact_t])
        # tau = r x f: the reading's torque moved to the tip.
        about_tip += sensed_t + np.cross(cell.sensor_m - tip_before, sensed_f)
    sensed /= steps
    contact /= steps
    about_tip /= steps
    assert float(np.linalg.norm(contact[:3])) > 6.0
    # About the sensor the contacts' levers are 5-6 cm: a torque well off zero.
    assert float(np.linalg.norm(contact[3:])) > 0.01
    np.testing.assert_allclose(sensed[:3], contact[:3], atol=0.02)
    np.testing.assert_allclose(sensed[3:], contact[3:], atol=0.001)
    # tau = r x f between the two points, with the sensor's own pose (not the model's
    # internal frames): the reading's torque about the tip.
    moved = contact[3:] + np.cross(cell.sensor_m - cell.tip_m, contact[:3])
    np.testing.assert_allclose(about_tip, moved, atol=0.002)


def test_a_start_inside_the_work_is_refused_in_one_line() -> None:
    cell = PegCell(build_peg_scene("peg-chamfer"))
    with pytest.raises(SimulationError, match="no start there"):
        cell.lowered(np.array([0.02, 0.0, 0.0]), np.array([0.0, 0.0, 0.0, 1.0]))


def test_chosen_starts_are_refused_for_a_peg_scene(tmp_path) -> None:
    with pytest.raises(InvalidArgumentError, match="has its own starts"):
        record_demonstrations("peg-square", tmp_path, count=1, surface_points_m=[(0, 0, 0)])


def _learned(scene_name: str, tmp_path):
    written = record_demonstrations(scene_name, tmp_path, count=2, seed=3)
    demos = [read_demonstration(item.path).demonstration for item in written]
    for demo in demos:
        assert demo.orientation_xyzw is not None
        assert demo.torque_nm is not None
        assert float(np.abs(demo.torque_nm).max()) > 0.01  # torque survived the MCAP file
    scene = build_peg_scene(scene_name)
    tip = written[0].run.reference_point_m
    record = learn_6d(demos, reference_point_m=tip, rotation_params=rotation_params_for(scene))
    return record, [item.run for item in written]


def test_the_chamfered_hole_gives_compliance_about_the_horizontal_axes(tmp_path) -> None:
    # The peg starts tilted 8 degrees (about x, then y) and 2.5 mm off the axis; the hand
    # only pushes down and holds its grip. The hole straightens it: the turn is the
    # contact's (no angular direction) about both horizontal axes, and the tip goes down.
    record, runs = _learned("peg-chamfer", tmp_path)
    assert all(run.end == "goal" and run.end_tilt_deg < 1.0 for run in runs)
    assert _angle_deg(np.array(record.direction), DOWN) < 5.0
    rotation = record.rotation
    assert rotation is not None
    assert rotation.direction is None
    assert len(rotation.compliant_axes) == 2
    for axis in rotation.compliant_axes:
        assert _angle_deg(np.array(axis), DOWN) > 80.0  # horizontal within 10 degrees
    assert rotation.reference_point_m == pytest.approx((0.0, 0.0, -0.06))


def test_the_square_hole_gives_compliance_about_the_vertical_axis(tmp_path) -> None:
    # Turned +-10 degrees in yaw, the peg's corners meet the chamfer, which turns it back
    # within the hole's play (0.25 mm at 8 mm: 1.8 degrees): compliance about z only.
    record, runs = _learned("peg-square", tmp_path)
    assert all(run.end == "goal" and run.end_yaw_deg < 2.0 for run in runs)
    assert _angle_deg(np.array(record.direction), DOWN) < 5.0
    rotation = record.rotation
    assert rotation is not None
    assert rotation.direction is None
    assert len(rotation.compliant_axes) == 1
    # The chamfer's corner forces also tilt the peg's torque a little off z (measured:
    # the axis 2-20 degrees from z over seeds 0-3).
    assert _angle_deg(np.array(rotation.compliant_axes[0]), DOWN) < 25.0


def test_the_tilted_plate_gives_compliance_about_its_tilt_axis(tmp_path) -> None:
    # The plate is tilted 10 degrees about x; the upright peg lands on its edge and the
    # contact turns its flat end onto the plate: one compliant axis, along x.
    record, runs = _learned("plate-tilted", tmp_path)
    assert all(run.end_tilt_deg < 1.0 for run in runs)
    rotation = record.rotation
    assert rotation is not None
    assert rotation.direction is None
    assert len(rotation.compliant_axes) == 1
    assert _angle_deg(np.array(rotation.compliant_axes[0]), np.array([1.0, 0.0, 0.0])) < 15.0
