import numpy as np
import pytest

from cprim.pipeline import analyse
from cprim.pipeline.agreement import agreed_direction
from cprim.pipeline.direction import halfplanes
from cprim.pipeline.geometry import angle_between_deg, angles_to_vectors, vectors_to_angles
from cprim.pipeline.synthetic import Cone, Teacher, demonstrate
from cprim.pipeline.synthetic.sets import DOWN

SQUARE = np.radians([[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]])


def free_windows(points_deg, per_demo):
    motion = angles_to_vectors(np.radians(np.asarray(points_deg, dtype=float)))
    owner = np.repeat(np.arange(len(points_deg) // per_demo), per_demo)
    return motion, owner


def test_free_space_demonstrations_average_each_counting_once():
    # Demonstration 0 has 3 windows at (4, 0), demonstration 1 has 1 window at (-2, 6):
    # each weighs the same, and the centre of Phi counts as one more observation.
    motion = angles_to_vectors(np.radians([[4.0, 0.0], [4.0, 0.0], [4.0, 0.0], [-2.0, 6.0]]))
    owner = np.array([0, 0, 0, 1])
    chosen = agreed_direction(
        motion,
        np.zeros((4, 3)),
        np.ones(4, dtype=bool),
        owner,
        projection_from_base=np.eye(3),
        phi_rad=SQUARE,
        center_rad=np.zeros(2),
        margin_rad=np.radians(20.0),
    )
    expected = np.radians([4.0 - 2.0 + 0.0, 0.0 + 6.0 + 0.0]) / 3.0
    np.testing.assert_allclose(chosen, expected, atol=np.radians(0.05))


def test_a_sliding_window_constrains_only_across_its_plane():
    # Motion and push in the x-z plane: the window says nothing about x, pins y to 0.
    motion = np.array([[np.sin(0.6), 0.0, np.cos(0.6)]])
    force = -np.array([[-np.sin(0.3), 0.0, np.cos(0.3)]])  # push tilted the other way
    chosen = agreed_direction(
        motion,
        force,
        np.zeros(1, dtype=bool),
        np.zeros(1, dtype=int),
        projection_from_base=np.eye(3),
        phi_rad=SQUARE,
        center_rad=np.radians([5.0, 8.0]),
        margin_rad=np.radians(10.0),
    )
    # x stays at the centre's (no evidence), y is halfway between the window (0) and the
    # centre (8 degrees): the centre is one observation against one demonstration.
    np.testing.assert_allclose(np.degrees(chosen), [5.0, 4.0], atol=0.05)


def test_the_choice_keeps_half_the_margin_inside_phi():
    # Evidence far outside Phi: the choice stops at Phi shrunk by half its radius.
    motion, owner = free_windows([[60.0, 0.0]] * 4, 2)
    margin = np.radians(20.0)
    chosen = agreed_direction(
        motion,
        np.zeros((4, 3)),
        np.ones(4, dtype=bool),
        owner,
        projection_from_base=np.eye(3),
        phi_rad=SQUARE,
        center_rad=np.zeros(2),
        margin_rad=margin,
    )
    normals, offsets = halfplanes(SQUARE)
    assert np.min(normals @ chosen - offsets) == pytest.approx(0.5 * margin, abs=1e-6)
    assert chosen[0] == pytest.approx(np.radians(10.0), abs=1e-6)


def test_more_funnel_demonstrations_average_the_bias_down():
    # Eight sides of a funnel, a bias of 5-10 degrees each: the least-squares choice is
    # nearer the truth than Phi's Chebyshev centre (set by the extreme constraints).
    cone = Cone(slope_deg=45.0)
    chosen_error, centre_error = [], []
    for seed in range(12):
        rng = np.random.default_rng(seed)
        demos = [
            demonstrate(
                cone,
                cone.surface_point_m(0.06, 45.0 * i),
                DOWN,
                Teacher(deviation_deg=10.0, bias_deg=rng.uniform(5.0, 10.0)),
                rng,
            )
            for i in range(8)
        ]
        result = analyse(demos)
        to_base = result.projection_from_base.T
        centre = to_base @ angles_to_vectors(result.center_rad)
        chosen_error.append(angle_between_deg(np.array(result.record.direction), DOWN))
        centre_error.append(angle_between_deg(centre, DOWN))
        np.testing.assert_allclose(
            vectors_to_angles((result.projection_from_base @ result.record.direction)[None])[0],
            result.chosen_rad,
            atol=1e-9,
        )
    assert np.median(chosen_error) < np.median(centre_error)
