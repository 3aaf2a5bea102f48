"""The cell's scenes and parameters: they build, place the tool, reject bad input."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from pydantic import ValidationError

from cprim.services.errors import InvalidArgumentError, StartOffSurfaceError, UnknownSceneError
from cprim.services.sim.cell import Cell, cell_xml
from cprim.services.sim.params import CellParams, SensorParams, make_params
from cprim.services.sim.scene import GoalKind
from cprim.services.sim.scenes import SCENES, build_scene
from cprim.services.sim.sensor import steps_per_sample

EXPECTED = {
    "free": (0, GoalKind.NONE),
    "groove": (2, GoalKind.LINE),
    "groove-inclined": (2, GoalKind.LINE),
    "wall": (1, GoalKind.NONE),
    "funnel": (12, GoalKind.POINT),
    "funnel-curved": (36, GoalKind.POINT),
    "funnel-tilted": (12, GoalKind.POINT),
    "funnel-shifted": (12, GoalKind.POINT),
}


def penetration_m(cell):
    """Deepest contact penetration of the tool, metres (0 without contacts)."""
    data = cell.data
    return max([0.0] + [-data.contact[i].dist for i in range(data.ncon)])


def test_the_registry_has_every_scene():
    assert set(SCENES) == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scene_builds_and_runs(name):
    scene = build_scene(name)
    plates, goal = EXPECTED[name]
    assert len(scene.plates) == plates
    assert scene.goal.kind is goal
    cell = Cell(scene, CellParams())
    assert cell.model.nq == 3
    assert cell.model.nu == 3
    assert cell.model.ngeom == plates + 1
    assert cell.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert cell.model.body_gravcomp[1] == 1.0
    mujoco.mj_forward(cell.model, cell.data)
    cell.step(10)
    cell.check()
    for plate in scene.plates:
        assert math.isclose(float(np.linalg.norm(plate.normal)), 1.0)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_starts_touch_the_surface_without_penetrating(name):
    scene = build_scene(name)
    cell = Cell(scene, CellParams())
    starts = np.vstack(
        [scene.demonstration_starts_m(4), scene.random_starts_m(10, np.random.default_rng(3))]
    )
    for start in starts:
        scene.check_tool_centre(start)
        cell.reset(start)
        assert penetration_m(cell) < 1e-9
        if scene.plates:
            gaps = scene.surface_gaps_m(start) - scene.tool_radius_m
            assert abs(gaps.min()) < 1e-9  # touching the nearest plate


def test_funnel_demonstration_starts_are_perpendicular():
    scene = build_scene("funnel")
    first, second = scene.demonstration_starts_m(2)
    assert abs(first[:2] @ second[:2]) < 1e-12
    assert math.isclose(np.linalg.norm(first[:2]), np.linalg.norm(second[:2]))


@pytest.mark.parametrize("name", ["funnel", "funnel-curved", "funnel-tilted", "funnel-shifted"])
def test_the_funnel_goal_is_the_rest_point_at_its_bottom(name):
    scene = build_scene(name)
    cell = Cell(scene, CellParams())
    cell.reset(scene.goal.point_m)
    assert penetration_m(cell) < 1e-9
    gaps = scene.surface_gaps_m(scene.goal.point_m) - scene.tool_radius_m
    assert np.sum(np.abs(gaps) < 1e-9) >= 3  # touches several walls at once
    assert gaps.min() > -1e-9


def test_shifted_and_tilted_funnels_move_their_goal():
    funnel = build_scene("funnel").goal.point_m
    shifted = build_scene("funnel-shifted").goal.point_m
    tilted = build_scene("funnel-tilted").goal.point_m
    np.testing.assert_allclose(shifted - funnel, [0.03, -0.02, 0.0], atol=1e-12)
    assert np.linalg.norm(tilted - funnel) > 0.01
    # The tilt is about the rim point (0.08, 0, 0.08): that point stays put.
    rim = np.array([0.08, 0.0, 0.08])
    pose = build_scene("funnel-tilted").pose
    np.testing.assert_allclose(pose.point(rim), rim, atol=1e-12)
    axis = pose.vector((0.0, 0.0, 1.0))
    assert math.isclose(math.degrees(math.acos(axis[2])), 15.0)


def test_groove_goal_is_a_line():
    goal = build_scene("groove").goal
    assert goal.distance_m(goal.point_m + np.array([0.05, 0.0, 0.0])) == pytest.approx(0.0)
    assert goal.distance_m(goal.point_m + np.array([0.0, 0.003, 0.004])) == pytest.approx(0.005)
    inclined = build_scene("groove-inclined").goal
    assert inclined.direction[2] == pytest.approx(-0.5)  # descends 30 degrees towards +x
    assert math.isnan(build_scene("wall").goal.distance_m([0, 0, 0]))


def test_tool_centre_from_a_chosen_surface_point():
    scene = build_scene("funnel")
    centre = scene.tool_centre_m([0.05, 0.0, 0.05])
    normal = np.array([-1.0, 0.0, 1.0]) / math.sqrt(2.0)
    np.testing.assert_allclose(centre, [0.05, 0.0, 0.05] + 0.005 * normal, atol=1e-12)
    assert np.array_equal(build_scene("free").tool_centre_m([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])


@pytest.mark.parametrize("name", ["funnel", "funnel-tilted", "funnel-shifted"])
def test_a_start_at_the_funnel_vertex_is_the_rest_point_whatever_the_plate_order(name):
    # At the vertex every wall's gap is 0 up to rounding (0 or 3.5e-18 m, the order
    # depending on the CPU): the tie rule must not pick a wall by those digits.
    scene = build_scene(name)
    vertex = scene.pose.point([0.0, 0.0, 0.0])
    centre = scene.tool_centre_m(vertex)
    assert scene.goal.distance_m(centre) < 1e-9
    for shift in range(1, len(scene.plates)):
        rolled = dataclasses.replace(scene, plates=scene.plates[shift:] + scene.plates[:shift])
        np.testing.assert_allclose(rolled.tool_centre_m(vertex), centre, rtol=0, atol=1e-12)


def test_a_start_on_the_groove_line_is_the_rest_line():
    scene = build_scene("groove")
    for x_m in (-0.02, 0.0, 0.03):  # points of the line where the two walls meet
        centre = scene.tool_centre_m(scene.pose.point([x_m, 0.0, 0.0]))
        assert scene.goal.distance_m(centre) < 1e-9


@pytest.mark.parametrize(
    ("name", "point"),
    [
        ("funnel", [0.05, 0.0, 0.07]),  # 14 mm above the wall
        ("funnel", [0.05, 0.0, 0.03]),  # inside the material
        ("funnel", [0.2, 0.0, 0.2]),  # on the plane, beyond the rim
        ("groove", [0.0, 0.02, 0.05]),
        ("wall", [0.0, -0.01, 0.0]),
    ],
)
def test_a_start_off_the_surfaces_is_rejected(name, point):
    with pytest.raises(StartOffSurfaceError, match=f"off the surfaces of scene '{name}'"):
        build_scene(name).tool_centre_m(point)


def test_a_floating_tool_centre_is_rejected():
    scene = build_scene("funnel")
    centre = scene.demonstration_starts_m(1)[0]
    with pytest.raises(StartOffSurfaceError, match="does not touch"):
        scene.check_tool_centre(centre + np.array([0.0, 0.0, 0.01]))
    with pytest.raises(StartOffSurfaceError, match="finite"):
        scene.check_tool_centre([0.0, math.nan, 0.0])


def test_unknown_scene_lists_the_known_ones():
    with pytest.raises(UnknownSceneError, match="'funel'") as info:
        build_scene("funel")
    for name in SCENES:
        assert name in str(info.value)


@pytest.mark.parametrize(
    ("field", "value"),
    [("tool_mass_kg", -1.0), ("mu", -0.1), ("timestep_s", 0.0), ("timestep_s", -0.001)],
)
def test_non_physical_cell_parameters(field, value):
    with pytest.raises(ValidationError, match=field):
        CellParams(**{field: value})
    with pytest.raises(InvalidArgumentError, match=f"{field}={value}") as info:
        make_params(CellParams, {field: value}, "cell parameter")
    assert "\n" not in str(info.value)


def test_cell_parameters_reach_the_model():
    params = CellParams(mu=0.4, timestep_s=0.002, tool_mass_kg=0.8, tool_radius_m=0.004)
    cell = Cell(build_scene("funnel", params.tool_radius_m), params)
    assert cell.model.opt.timestep == 0.002
    assert cell.model.body_mass[1] == pytest.approx(0.8)
    assert cell.model.geom_size[-1][0] == pytest.approx(0.004)
    assert np.all(cell.model.geom_friction[:, 0] == pytest.approx(0.4))
    assert 'margin="0"' in cell_xml(cell.scene, params)


def test_sensor_rate_must_fit_the_time_step():
    assert steps_per_sample(100.0, 0.001) == 10
    assert steps_per_sample(250.0, 0.002) == 2
    with pytest.raises(InvalidArgumentError, match="rate_hz=300"):
        steps_per_sample(300.0, 0.001)
    with pytest.raises(ValidationError):
        SensorParams(force_noise_n=-1.0)
