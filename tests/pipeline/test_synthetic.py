"""Synthetic demonstrations: Coulomb physics, scene geometry, determinism, rotation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cprim.pipeline.synthetic import (
    Cone,
    FreeSpace,
    Teacher,
    VGroove,
    Wall,
    demonstrate,
    rotate_demonstration,
)
from cprim.schemas.demonstration import Demonstration

MU = 0.25
FRICTION_ANGLE_DEG = math.degrees(math.atan(MU))
EXACT = Teacher(force_noise_n=0.0, position_noise_m=0.0, mu=MU)


def unit_rows(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cosine = np.sum(unit_rows(a) * unit_rows(b), axis=-1)
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


def split_normal(force_n: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normal component (N,) and tangential part (N, 3) of forces against one normal."""
    normal_part = force_n @ normal
    return normal_part, force_n - normal_part[:, None] * normal


# --- wall ---------------------------------------------------------------------------------


def test_sliding_on_a_wall_follows_coulomb_exactly() -> None:
    wall = Wall(point_m=(0.0, 0.0, 0.1), normal=(0.0, 0.0, 1.0))
    push = np.array([1.0, 0.0, -1.0]) / math.sqrt(2.0)
    demo = demonstrate(
        wall, (0.02, 0.01, 0.3), push, EXACT, np.random.default_rng(1), max_duration_s=3.0
    )

    assert len(demo.position_m) == 301  # a wall has no goal: it runs to max_duration_s
    normal = np.array(wall.normal)
    f_normal, f_tangent = split_normal(demo.force_n, normal)
    assert (f_normal > 1.0).all()  # pressed into the wall
    np.testing.assert_allclose(np.linalg.norm(f_tangent, axis=1), MU * f_normal, rtol=0, atol=1e-9)

    np.testing.assert_allclose(demo.position_m[0], [0.02, 0.01, 0.1], atol=1e-15)  # projected
    np.testing.assert_allclose(demo.position_m[:, 2], 0.1, rtol=0, atol=1e-12)  # stays in plane
    step_m = np.diff(demo.position_m, axis=0)
    cosine = np.sum(unit_rows(step_m) * unit_rows(f_tangent[:-1]), axis=1)
    np.testing.assert_allclose(cosine, -1.0, atol=1e-9)  # friction opposes the motion

    speed_m_s = np.linalg.norm(step_m, axis=1) * EXACT.rate_hz
    assert (speed_m_s > 0.2 * EXACT.speed_m_s).all()
    assert (speed_m_s < 2.0 * EXACT.speed_m_s).all()
    # Quasi-statics: push_n sin45 (1 - mu) / c at 45 degrees, within the push's 3-degree wobble.
    expected = EXACT.speed_m_s * math.sqrt(0.5) * (1 - MU)
    np.testing.assert_allclose(speed_m_s, expected, rtol=0.1)


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(
    normal=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
    tilt_deg=st.floats(20.0, 80.0),
    azimuth_deg=st.floats(0.0, 360.0),
    mu=st.one_of(st.just(0.0), st.floats(0.01, 0.3)),
)
def test_coulomb_holds_for_any_wall_and_push(
    normal: tuple[float, float, float], tilt_deg: float, azimuth_deg: float, mu: float
) -> None:
    wall = Wall(normal=normal)
    n = np.array(wall.normal)
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = unit_rows(np.cross(n, helper))
    e2 = np.cross(n, e1)
    tilt, azimuth = math.radians(tilt_deg), math.radians(azimuth_deg)
    tangent = math.cos(azimuth) * e1 + math.sin(azimuth) * e2
    push = -math.cos(tilt) * n + math.sin(tilt) * tangent
    teacher = Teacher(force_noise_n=0.0, position_noise_m=0.0, mu=mu, deviation_deg=0.0)
    demo = demonstrate(
        wall, (0.0, 0.0, 0.0), push, teacher, np.random.default_rng(0), max_duration_s=0.5
    )

    f_normal, f_tangent = split_normal(demo.force_n, n)
    np.testing.assert_allclose(f_normal, teacher.push_n * math.cos(tilt), rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(f_tangent, axis=1), mu * f_normal, atol=1e-9)
    step_m = np.diff(demo.position_m, axis=0)
    np.testing.assert_allclose(step_m @ n, 0.0, atol=1e-12)
    assert (angle_deg(step_m, np.broadcast_to(tangent, step_m.shape)) < 1e-5).all()
    if mu > 0:
        assert (angle_deg(f_tangent[:-1], -step_m) < 1e-5).all()


def test_pushing_inside_the_friction_cone_sticks_and_stops_after_half_a_second() -> None:
    push = np.array([math.sin(math.radians(10.0)), 0.0, -math.cos(math.radians(10.0))])
    teacher = Teacher(force_noise_n=0.0, position_noise_m=0.0, deviation_deg=0.0)
    demo = demonstrate(Wall(), (0.0, 0.0, 0.0), push, teacher, np.random.default_rng(2))

    assert len(demo.position_m) == 51
    assert demo.duration_s == pytest.approx(0.5)
    np.testing.assert_array_equal(demo.position_m, 0.0)
    np.testing.assert_allclose(
        demo.force_n, np.broadcast_to(-teacher.push_n * push, (51, 3)), atol=1e-12
    )


def test_pushing_away_from_a_wall_leaves_it_without_force() -> None:
    teacher = Teacher(force_noise_n=0.0, position_noise_m=0.0, deviation_deg=0.0)
    demo = demonstrate(
        Wall(),
        (0.0, 0.0, 0.0),
        (0.0, 0.6, 0.8),
        teacher,
        np.random.default_rng(3),
        max_duration_s=1.0,
    )

    np.testing.assert_array_equal(demo.force_n, 0.0)
    np.testing.assert_allclose(demo.position_m[-1], [0.0, 0.6 * 0.03, 0.8 * 0.03], atol=1e-12)


# --- cone ---------------------------------------------------------------------------------


@pytest.mark.parametrize("azimuth_deg", [0.0, 90.0, 180.0, 270.0])
def test_funnel_slides_down_the_slope_to_the_axis(azimuth_deg: float) -> None:
    cone = Cone(apex_m=(0.1, -0.2, 0.05), slope_deg=45.0)
    start = cone.surface_point_m(0.05, azimuth_deg)
    demo = demonstrate(
        cone, start, (0.0, 0.0, -1.0), EXACT, np.random.default_rng(int(azimuth_deg))
    )

    end = demo.position_m[-1]
    assert math.hypot(end[0] - 0.1, end[1] + 0.2) < 0.003
    assert demo.duration_s < 9.0  # it reached the goal, not the time limit

    azimuth = math.radians(azimuth_deg)
    down_slope = -np.array([math.cos(azimuth), math.sin(azimuth), 1.0]) / math.sqrt(2.0)
    net = demo.position_m[-1] - demo.position_m[0]
    assert angle_deg(net, down_slope) < 10.0

    normals = np.array([cone.normal_at(p) for p in demo.position_m])
    np.testing.assert_allclose(angle_deg(demo.force_n, normals), FRICTION_ANGLE_DEG, atol=1e-6)
    distances = np.array([cone.signed_distance_m(p) for p in demo.position_m])
    np.testing.assert_allclose(distances, 0.0, atol=1e-12)  # stays on the curved wall


def test_funnel_with_sensor_noise_still_ends_at_the_axis() -> None:
    cone = Cone()
    demo = demonstrate(
        cone, cone.surface_point_m(0.05, 30.0), (0, 0, -1), Teacher(), np.random.default_rng(4)
    )

    assert np.hypot(*demo.position_m[-1, :2]) < 0.003 + 4 * 5e-5
    normals = np.array([cone.normal_at(cone.project_m(p)) for p in demo.position_m])
    mean_angle = float(np.mean(angle_deg(demo.force_n, normals)))
    assert mean_angle == pytest.approx(FRICTION_ANGLE_DEG, abs=1.0)


# --- groove -------------------------------------------------------------------------------


@pytest.mark.parametrize(("start_y_m", "wall"), [(0.04, "a"), (-0.04, "b")])
def test_groove_slides_down_the_correct_wall_to_the_line(start_y_m: float, wall: str) -> None:
    groove = VGroove(bottom_z_m=0.02, wall_angle_deg=45.0)
    normal = groove.normal_a if wall == "a" else groove.normal_b
    other = groove.normal_b if wall == "a" else groove.normal_a
    start = groove.surface_point_m(0.01, start_y_m) + np.array([0.0, 0.0, 0.005])
    demo = demonstrate(groove, start, (0, 0, -1), EXACT, np.random.default_rng(5))

    assert abs(demo.position_m[-1, 1]) < 0.003
    assert demo.duration_s < 9.0
    assert (np.sign(demo.position_m[:, 1]) == np.sign(start_y_m)).all()
    for point in demo.position_m:
        np.testing.assert_allclose(groove.contact_normals(point), [normal], atol=1e-12)
    np.testing.assert_allclose(
        angle_deg(demo.force_n, np.broadcast_to(normal, demo.force_n.shape)),
        FRICTION_ANGLE_DEG,
        atol=1e-6,
    )
    assert (angle_deg(demo.force_n, np.broadcast_to(other, demo.force_n.shape)) > 60.0).all()


def test_groove_geometry() -> None:
    groove = VGroove(bottom_z_m=0.0, wall_angle_deg=45.0)
    np.testing.assert_allclose(
        groove.contact_normals((0.3, 0.0, 0.0)), [groove.normal_a, groove.normal_b]
    )
    assert groove.contact_normals((0.0, 0.01, 0.02)).shape == (0, 3)
    np.testing.assert_allclose(groove.project_m((0.0, 0.02, 0.0)), [0.0, 0.01, 0.01])
    np.testing.assert_allclose(
        groove.project_m((0.0, 0.001, -0.05)), [0.0, 0.0, 0.0]
    )  # below the line
    assert groove.signed_distance_m((0.0, -0.02, 0.0)) == pytest.approx(-0.02 / math.sqrt(2))
    assert groove.signed_distance_m((0.0, 0.0, 0.01)) == pytest.approx(0.01 / math.sqrt(2))
    np.testing.assert_allclose(groove.ground_truth_direction((1, 0, 0)), [0, 0, -1])
    with pytest.raises(ValueError, match="wall_angle_deg"):
        VGroove(wall_angle_deg=90.0)


def test_cone_and_wall_geometry() -> None:
    cone = Cone(apex_m=(0.0, 0.0, 0.0), slope_deg=45.0)
    np.testing.assert_allclose(cone.project_m((0.0, 0.02, 0.0)), [0.0, 0.01, 0.01])
    np.testing.assert_allclose(cone.project_m((0.0, 0.0, -0.1)), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(
        cone.contact_normals((0.03, 0.0, 0.03)), [[-math.sqrt(0.5), 0.0, math.sqrt(0.5)]]
    )
    assert cone.contact_normals((0.03, 0.0, 0.04)).shape == (0, 3)
    assert cone.signed_distance_m((0.0, 0.0, 0.01)) > 0 > cone.signed_distance_m((0.02, 0.0, 0.0))
    assert cone.at_goal((0.001, 0.002, 0.5), 0.003)
    assert not cone.at_goal((0.003, 0.0, 0.003), 0.003)

    wall = Wall(point_m=(1.0, 0.0, 0.0), normal=(2.0, 0.0, 0.0))
    assert wall.normal == (1.0, 0.0, 0.0)
    np.testing.assert_allclose(wall.project_m((0.5, 2.0, 3.0)), [1.0, 2.0, 3.0])
    assert wall.signed_distance_m((0.5, 2.0, 3.0)) == pytest.approx(-0.5)
    assert not wall.at_goal((1.0, 0.0, 0.0), 1e3)
    assert FreeSpace().contact_normals((0, 0, 0)).shape == (0, 3)
    assert FreeSpace().signed_distance_m((0, 0, 0)) == math.inf
    np.testing.assert_allclose(FreeSpace().ground_truth_direction((0, 3, 4)), [0, 0.6, 0.8])


# --- free space and the teacher -----------------------------------------------------------


def test_free_space_reads_only_noise_and_moves_along_the_push() -> None:
    teacher = Teacher(position_noise_m=0.0, force_noise_n=0.1, deviation_deg=3.0)
    push = np.array([0.0, 0.6, -0.8])
    demo = demonstrate(
        FreeSpace(), (0.1, 0.2, 0.3), push, teacher, np.random.default_rng(6), max_duration_s=3.0
    )

    assert len(demo.force_n) == 301
    assert np.abs(demo.force_n.mean(axis=0)).max() < 0.03
    np.testing.assert_allclose(demo.force_n.std(axis=0), 0.1, rtol=0.15)
    step_m = np.diff(demo.position_m, axis=0)
    deviation = angle_deg(step_m, np.broadcast_to(push, step_m.shape))
    assert deviation.max() <= 3.0 + 1e-6
    assert deviation.max() > 2.9  # the wobble reaches its peak at some sample of the push
    np.testing.assert_allclose(np.linalg.norm(step_m, axis=1) * 100.0, teacher.speed_m_s, rtol=1e-9)
    # the wobble is slow: successive steps differ by far less than the peak
    assert angle_deg(step_m[1:], step_m[:-1]).max() < 0.5


def test_bias_is_a_constant_deviation_and_sensor_bias_is_added() -> None:
    teacher = Teacher(
        deviation_deg=0.0,
        bias_deg=5.0,
        force_noise_n=0.0,
        position_noise_m=0.0,
        force_bias_n=(0.5, -0.2, 0.1),
    )
    demo = demonstrate(
        FreeSpace(), (0, 0, 0), (1, 0, 0), teacher, np.random.default_rng(7), max_duration_s=1.0
    )

    step_m = np.diff(demo.position_m, axis=0)
    np.testing.assert_allclose(
        angle_deg(step_m, np.broadcast_to([1.0, 0, 0], step_m.shape)), 5.0, atol=1e-6
    )
    np.testing.assert_allclose(demo.force_n, np.broadcast_to([0.5, -0.2, 0.1], demo.force_n.shape))


def test_demonstration_streams_share_one_clock() -> None:
    demo = demonstrate(
        Wall(),
        (0, 0, 0),
        (1, 0, -1),
        Teacher(rate_hz=250.0),
        np.random.default_rng(8),
        max_duration_s=1.0,
    )

    assert isinstance(demo, Demonstration)
    assert demo.frame_id == "base"
    assert demo.source == "synthetic"
    assert demo.orientation_xyzw is None
    assert demo.torque_nm is None
    np.testing.assert_array_equal(demo.pose_t_ns, demo.wrench_t_ns)
    np.testing.assert_array_equal(demo.pose_t_ns, np.arange(251) * 4_000_000)


def test_same_seed_gives_identical_arrays() -> None:
    cone = Cone()
    start = cone.surface_point_m(0.04, 45.0)

    def run(seed: int) -> Demonstration:
        return demonstrate(
            cone, start, (0, 0, -1), Teacher(bias_deg=2.0), np.random.default_rng(seed)
        )

    first, again, other = run(11), run(11), run(12)
    np.testing.assert_array_equal(first.position_m, again.position_m)
    np.testing.assert_array_equal(first.force_n, again.force_n)
    np.testing.assert_array_equal(first.pose_t_ns, again.pose_t_ns)
    assert not np.array_equal(first.force_n[:10], other.force_n[:10])


def test_bad_parameters_are_rejected() -> None:
    with pytest.raises(ValueError, match="push_n"):
        Teacher(push_n=0.0)
    with pytest.raises(ValueError, match="mu"):
        Teacher(mu=-0.1)
    with pytest.raises(ValueError, match="force_bias_n"):
        Teacher(force_bias_n=(0.0, 0.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="normal"):
        Wall(normal=(0.0, 0.0, 0.0))
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="already at the scene's goal"):
        demonstrate(Cone(), (0.001, 0.0, 0.001), (0, 0, -1), Teacher(), rng)
    with pytest.raises(ValueError, match="fewer than 2 samples"):
        demonstrate(Wall(), (0, 0, 0), (1, 0, -1), Teacher(), rng, max_duration_s=0.005)
    with pytest.raises(ValueError, match="desired_direction"):
        demonstrate(Wall(), (0, 0, 0), (0, 0, 0), Teacher(), rng)


# --- rotation -----------------------------------------------------------------------------


def test_rotate_demonstration_is_a_rigid_rotation() -> None:
    rng = np.random.default_rng(9)
    base = demonstrate(Wall(), (0, 0, 0), (1, 0, -1), Teacher(), rng, max_duration_s=1.0)
    count = len(base.position_m)
    demo = base.model_copy(
        update={
            "orientation_xyzw": Rotation.random(count, random_state=1).as_quat(),
            "torque_nm": rng.normal(size=(count, 3)),
        }
    )
    rotation = Rotation.random(random_state=2)
    matrix = rotation.as_matrix()
    turned = rotate_demonstration(demo, matrix)

    for name in ("position_m", "force_n", "torque_nm"):
        before, after = getattr(demo, name), getattr(turned, name)
        np.testing.assert_allclose(
            np.linalg.norm(after, axis=1), np.linalg.norm(before, axis=1), rtol=1e-12
        )
    mean_step = np.diff(demo.position_m, axis=0).mean(axis=0)
    np.testing.assert_allclose(
        np.diff(turned.position_m, axis=0).mean(axis=0), matrix @ mean_step, atol=1e-15
    )
    assert not np.allclose(turned.position_m, demo.position_m)

    # orientation: q' = q_R * q, so the tool's axes turn with the scene
    tool_x = Rotation.from_quat(demo.orientation_xyzw).apply([1.0, 0.0, 0.0])
    turned_x = Rotation.from_quat(turned.orientation_xyzw).apply([1.0, 0.0, 0.0])
    np.testing.assert_allclose(turned_x, tool_x @ matrix.T, atol=1e-12)

    back = rotate_demonstration(turned, matrix.T)
    np.testing.assert_allclose(back.force_n, demo.force_n, atol=1e-12)
    np.testing.assert_array_equal(back.pose_t_ns, demo.pose_t_ns)
    assert back.source == demo.source


def test_rotated_scene_equals_rotated_demonstration() -> None:
    """Simulating in a rotated wall is the same as rotating the demonstration."""
    rotation = Rotation.from_euler("xyz", [20.0, -35.0, 110.0], degrees=True).as_matrix()
    teacher = Teacher(force_noise_n=0.0, position_noise_m=0.0, deviation_deg=0.0)
    push = np.array([1.0, 0.5, -1.0])
    start = np.array([0.01, 0.02, 0.0])
    demo = demonstrate(Wall(), start, push, teacher, np.random.default_rng(0), max_duration_s=1.0)
    tilted = Wall(normal=tuple(rotation @ [0.0, 0.0, 1.0]))
    direct = demonstrate(
        tilted,
        rotation @ start,
        rotation @ push,
        teacher,
        np.random.default_rng(0),
        max_duration_s=1.0,
    )
    turned = rotate_demonstration(demo, rotation)

    np.testing.assert_allclose(direct.position_m, turned.position_m, atol=1e-12)
    np.testing.assert_allclose(direct.force_n, turned.force_n, atol=1e-12)


def test_rotate_demonstration_rejects_a_reflection() -> None:
    demo = demonstrate(
        FreeSpace(), (0, 0, 0), (1, 0, 0), Teacher(), np.random.default_rng(0), max_duration_s=0.1
    )
    with pytest.raises(ValueError, match="proper rotation"):
        rotate_demonstration(demo, np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="3x3"):
        rotate_demonstration(demo, np.eye(2))
