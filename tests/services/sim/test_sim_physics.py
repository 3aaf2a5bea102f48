"""Physics of the cell in real MuJoCo: Coulomb friction, demonstrations, determinism."""

import math

import numpy as np
import pytest

from cprim.pipeline import learn
from cprim.pipeline.synthetic.sets import WALL_PUSH
from cprim.services.errors import InvalidStartError
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams, SensorParams, TeacherParams
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import DemonstrationEnd, demonstrate

QUIET = SensorParams(force_noise_n=0.0, position_noise_m=0.0)


def slide(scene_name, start, push_n, mu, *, steps=1500, damping=140.0):
    """Push the tool with ``push - c v``; return (forces, velocities) of the last 2/3."""
    cell = Cell(build_scene(scene_name), CellParams(mu=mu))
    cell.reset(start)
    forces, velocities = [], []
    for k in range(steps):
        cell.apply_force(np.asarray(push_n) - damping * cell.velocity_m_s)
        cell.step()
        if k > steps // 3:
            forces.append(cell.contact_force_n.copy())
            velocities.append(cell.velocity_m_s.copy())
    return cell, np.array(forces), np.array(velocities)


def coulomb(forces, velocities, normal):
    normal_n = forces @ normal
    tangential = forces - np.outer(normal_n, normal)
    sliding = velocities - np.outer(velocities @ normal, normal)
    ratio = np.linalg.norm(tangential, axis=1) / normal_n
    cosine = np.sum(tangential * sliding, axis=1) / (
        np.linalg.norm(tangential, axis=1) * np.linalg.norm(sliding, axis=1)
    )
    return normal_n, ratio, cosine


@pytest.mark.parametrize("mu", [0.25, 0.5])
def test_sliding_on_the_wall_obeys_coulomb(mu):
    scene = build_scene("wall")
    start = scene.demonstration_starts_m(1)[0]
    _, forces, velocities = slide("wall", start, 7.0 * WALL_PUSH, mu)
    normal_n, ratio, cosine = coulomb(forces, velocities, scene.plates[0].normal)
    assert np.all(normal_n > 4.0)
    np.testing.assert_allclose(ratio, mu, rtol=0.02)
    assert np.all(cosine < -0.999)  # friction opposes the motion
    speed = np.linalg.norm(velocities, axis=1)
    assert 0.01 < np.median(speed) < 0.05


def test_sliding_down_a_funnel_wall_obeys_coulomb():
    scene = build_scene("funnel")
    start = scene.tool_centre_m(scene.pose.point(scene.spread_local(0)))
    cell, forces, velocities = slide("funnel", start, [0.0, 0.0, -7.0], 0.25, steps=1200)
    assert cell.position_m[0] > 0.01  # still on the first wall
    normal = scene.plates[0].normal  # the face at azimuth 0
    normal_n, ratio, cosine = coulomb(forces, velocities, normal)
    # F_n = 7 cos 45 on a 45-degree wall
    np.testing.assert_allclose(normal_n, 7.0 * math.cos(math.radians(45.0)), rtol=0.02)
    np.testing.assert_allclose(ratio, 0.25, rtol=0.02)
    assert np.all(cosine < -0.999)


@pytest.mark.parametrize(
    ("name", "end"),
    [
        ("funnel", DemonstrationEnd.GOAL),
        ("funnel-curved", DemonstrationEnd.GOAL),
        ("funnel-tilted", DemonstrationEnd.GOAL),
        ("funnel-shifted", DemonstrationEnd.GOAL),
        ("groove", DemonstrationEnd.GOAL),
        ("groove-inclined", DemonstrationEnd.GOAL),
        ("wall", DemonstrationEnd.TIME),
        ("free", DemonstrationEnd.TIME),
    ],
)
def test_a_demonstration_ends_where_expected(name, end):
    scene = build_scene(name)
    cell = Cell(scene, CellParams())
    teacher = TeacherParams()
    for index, start in enumerate(scene.demonstration_starts_m(2)):
        run = demonstrate(cell, start, np.random.default_rng(index), teacher=teacher)
        assert run.end is end
        demo = run.demonstration
        assert demo.frame_id == "base"
        np.testing.assert_array_equal(np.diff(demo.pose_t_ns), 10_000_000)  # 100 Hz
        speed = np.linalg.norm(np.diff(demo.position_m, axis=0), axis=1) * 100.0
        assert 0.015 < np.median(speed) < 0.06  # a few cm/s
        if end is DemonstrationEnd.GOAL:
            assert run.distance_to_goal_m < teacher.goal_radius_m
            assert 4.0 < run.mean_force_n < 8.0
            assert run.travel_m > 0.05
        elif name == "wall":
            assert abs(run.end_m[1] + scene.tool_radius_m) < 5e-4  # still on the wall
            assert run.end_m[0] - run.start_m[0] > 0.06  # slid along +x
        else:
            np.testing.assert_allclose(run.end_m - run.start_m, [0, 0, -0.15], atol=0.01)
            assert run.mean_force_n < 0.5


def test_the_same_seed_gives_the_same_demonstration():
    scene = build_scene("funnel-tilted")
    cell = Cell(scene, CellParams())
    start = scene.demonstration_starts_m(1)[0]
    runs = [demonstrate(cell, start, np.random.default_rng(seed)) for seed in (5, 5, 6)]
    first, again, other = (run.demonstration for run in runs)
    np.testing.assert_array_equal(first.position_m, again.position_m)
    np.testing.assert_array_equal(first.force_n, again.force_n)
    assert not np.array_equal(first.force_n, other.force_n)


def test_sensor_noise_and_bias_are_added():
    scene = build_scene("free")
    cell = Cell(scene, CellParams())
    sensor = SensorParams(force_noise_n=0.5, force_bias_n=(1.0, 0.0, -2.0))
    demo = demonstrate(cell, [0, 0, 0], np.random.default_rng(0), sensor=sensor).demonstration
    np.testing.assert_allclose(demo.force_n.mean(axis=0), [1.0, 0.0, -2.0], atol=0.1)
    np.testing.assert_allclose(demo.force_n.std(axis=0), 0.5, rtol=0.15)


def test_a_start_at_the_goal_is_rejected():
    scene = build_scene("funnel")
    with pytest.raises(InvalidStartError, match="already at the goal"):
        demonstrate(Cell(scene, CellParams()), scene.goal.point_m, np.random.default_rng(0))


def learned(name, count=2, seed=0):
    scene = build_scene(name)
    cell = Cell(scene, CellParams())
    starts = scene.demonstration_starts_m(count)
    demos = [
        demonstrate(cell, start, np.random.default_rng([seed, i]), sensor=QUIET).demonstration
        for i, start in enumerate(starts)
    ]
    return learn(demos)


def test_two_perpendicular_funnel_demonstrations_learn_two_axes_down():
    record = learned("funnel")
    assert record.n_compliant_axes == 2
    angle = math.degrees(math.acos(-record.direction[2]))
    assert angle < 3.0


def test_groove_from_both_walls_learns_one_axis():
    record = learned("groove")
    assert record.n_compliant_axes == 1
    assert math.degrees(math.acos(-record.direction[2])) < 3.0
    assert abs(record.compliant_axes[0][1]) > 0.99  # across the groove
