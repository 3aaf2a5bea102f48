import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from cprim.pipeline import analyse
from cprim.pipeline.agreement import agreed_direction
from cprim.pipeline.direction import halfplanes
from cprim.pipeline.geometry import (
    angle_between_deg,
    angles_to_vectors,
    vectors_to_angles,
)
from cprim.pipeline.geometry import normalize as normalize_rows
from cprim.pipeline.synthetic import Cone, Teacher, demonstrate
from cprim.pipeline.synthetic.sets import DOWN

SQUARE = np.radians([[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]])


def free_windows(points_deg, per_demo):
    motion = angles_to_vectors(np.radians(np.asarray(points_deg, dtype=float)))
    owner = np.repeat(np.arange(len(points_deg) // per_demo), per_demo)
    return motion, owner


def test_free_space_demonstrations_weigh_by_what_they_show():
    # Demonstration 0 has 3 windows at (4, 0), demonstration 1 has 1 window at (-2, 6).
    # k equal windows at m tell the demonstration's intention u = m with information k; u is
    # the desired x plus a bias of unit variance, so the demonstration tells x with weight
    # k / (k + 1) (3/4 and 1/2); the centre of Phi (0, 0) counts as one more.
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
    weights = np.array([0.75, 0.5, 1.0])
    points = np.array([[4.0, 0.0], [-2.0, 6.0], [0.0, 0.0]])
    expected = np.radians(weights @ points / weights.sum())
    np.testing.assert_allclose(chosen, expected, atol=np.radians(0.02))


def test_many_windows_of_one_demonstration_count_as_one_demonstration():
    # 40 windows at (6, 0) against one demonstration of 40 windows at (0, 6): the mean of the
    # two intentions and the centre, each weighing nearly one (40/41), whatever the counts.
    motion = angles_to_vectors(np.radians([[6.0, 0.0]] * 40 + [[0.0, 6.0]] * 40))
    owner = np.repeat([0, 1], 40)
    chosen = agreed_direction(
        motion,
        np.zeros((80, 3)),
        np.ones(80, dtype=bool),
        owner,
        projection_from_base=np.eye(3),
        phi_rad=SQUARE,
        center_rad=np.zeros(2),
        margin_rad=np.radians(20.0),
    )
    weight = 40.0 / 41.0
    expected = weight * np.array([6.0, 6.0]) / (2.0 * weight + 1.0)
    np.testing.assert_allclose(np.degrees(chosen), expected, atol=0.02)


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
    # x stays at the centre's (no evidence). In y the window tells its demonstration's
    # intention (0) with information 1, so the demonstration weighs 1/2 against the
    # centre's 1 (8 degrees): y = 8 / 1.5.
    np.testing.assert_allclose(np.degrees(chosen), [5.0, 8.0 / 1.5], atol=0.05)


def test_a_sliding_demonstration_leaves_the_push_it_cannot_show_to_its_approach():
    # Two perpendicular demonstrations, each 30 sliding windows whose plane (motion, push)
    # holds its intention u_j and one axis (y for 0, x for 1), so they pin only u_0,x and
    # u_1,y; and 5 free-space approach windows along u_j, which show both components.
    # u_0 = (3, 4) and u_1 = (-5, 1) degrees; Phi's centre at their mean (-1, 2.5), so only
    # the demonstrations' weights move the answer. Each demonstration's information is
    # A_0 = diag(35, 5), A_1 = diag(5, 35) (one per window and component it pins), and it
    # tells x with weight H = A (A + I)^-1. One direction fitted to every window (each
    # demonstration's windows weighing 1/35) would give x = 0.6, 1.6 degrees off the mean:
    # demonstration 0's 30 sliding windows outvote demonstration 1's 5 approach windows.
    intentions_deg = np.array([[3.0, 4.0], [-5.0, 1.0]])
    axes = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    motion, force, free, owner = [], [], [], []
    for j, (u_deg, axis) in enumerate(zip(intentions_deg, axes, strict=True)):
        u = angles_to_vectors(np.radians(u_deg))
        slide = normalize_rows(u + 2.0 * axis)
        push = normalize_rows(u - 0.5 * axis)
        motion += [slide] * 30 + [u] * 5
        force += [-5.0 * push] * 30 + [np.zeros(3)] * 5
        free += [False] * 30 + [True] * 5
        owner += [j] * 35
    mean_deg = intentions_deg.mean(axis=0)
    chosen = agreed_direction(
        np.array(motion),
        np.array(force),
        np.array(free),
        np.array(owner),
        projection_from_base=np.eye(3),
        phi_rad=SQUARE,
        center_rad=np.radians(mean_deg),
        margin_rad=np.radians(20.0),
    )
    weights = [np.diag([35 / 36, 5 / 6]), np.diag([5 / 6, 35 / 36]), np.eye(2)]
    points = [*intentions_deg, mean_deg]
    expected = np.linalg.solve(
        sum(weights), sum(w @ p for w, p in zip(weights, points, strict=True))
    )
    np.testing.assert_allclose(np.degrees(chosen), expected, atol=0.05)
    assert np.degrees(chosen) == pytest.approx(mean_deg, abs=0.25)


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
    for draw in range(12):
        rng = np.random.default_rng(draw)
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


def _ring(radius_deg: float, count: int = 64) -> np.ndarray:
    angle = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    return np.radians(radius_deg) * np.stack([np.cos(angle), np.sin(angle)], axis=1)


demo_points = st.lists(
    st.tuples(
        st.floats(-6.0, 6.0), st.floats(-6.0, 6.0), st.integers(1, 12)
    ),  # (x, y) degrees, windows
    min_size=1,
    max_size=6,
)


@seed(10)
@settings(max_examples=60, deadline=None)
@given(demos=demo_points, centre=st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)))
def test_free_space_demonstrations_weigh_k_over_k_plus_one_in_any_order(demos, centre):
    # Free-space windows only: demonstration j with k_j windows at m_j tells x with weight
    # k_j / (k_j + 1) (its windows about its intention, its intention about x, equal
    # variances), the centre with weight 1; the order of the demonstrations does not matter.
    points = np.array([[x, y] for x, y, _ in demos])
    counts = np.array([k for _, _, k in demos])
    motion = angles_to_vectors(np.radians(np.repeat(points, counts, axis=0)))
    owner = np.repeat(np.arange(len(demos)), counts)
    arguments = {
        "projection_from_base": np.eye(3),
        "phi_rad": _ring(40.0),
        "center_rad": np.radians(centre),
        "margin_rad": np.radians(39.0),
    }
    free = np.ones(len(owner), dtype=bool)
    chosen = agreed_direction(motion, np.zeros((len(owner), 3)), free, owner, **arguments)
    weights = counts / (counts + 1.0)
    expected = (weights @ points + np.array(centre)) / (weights.sum() + 1.0)
    # Small angles: the chord is the angular difference to within (6 deg)^2 / 2 relative.
    np.testing.assert_allclose(np.degrees(chosen), expected, atol=0.03)
    reverse = len(demos) - 1 - owner
    flipped = agreed_direction(motion, np.zeros((len(owner), 3)), free, reverse, **arguments)
    np.testing.assert_allclose(flipped, chosen, atol=1e-9)


@seed(12)
@settings(max_examples=40, deadline=None)
@given(
    turn_rad=st.floats(0.0, 2.0 * np.pi),
    offsets=st.lists(st.tuples(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0)), min_size=2, max_size=4),
)
def test_the_choice_turns_with_the_evidence_about_the_projection_axis(turn_rad, offsets):
    # Sliding and approach windows around a funnel's sides; turning every vector and Phi
    # about the projection axis turns the chosen point by the same angle.
    motion, force, free, owner = [], [], [], []
    for j, offset in enumerate(offsets):
        side = 2.0 * np.pi * j / len(offsets)
        radial = np.array([np.cos(side), np.sin(side), 0.0])
        u = angles_to_vectors(np.radians(np.asarray(offset)))
        slide = normalize_rows(u + radial)
        push = normalize_rows(u - 0.5 * radial)
        motion += [slide] * 6 + [u] * 2
        force += [-4.0 * push] * 6 + [np.zeros(3)] * 2
        free += [False] * 6 + [True] * 2
        owner += [j] * 8
    c, s = np.cos(turn_rad), np.sin(turn_rad)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    phi = _ring(30.0, 48) + np.radians([1.0, -2.0])
    centre = np.radians([0.5, 0.25])
    common = {"projection_from_base": np.eye(3), "margin_rad": np.radians(25.0)}
    chosen = agreed_direction(
        np.array(motion),
        np.array(force),
        np.array(free),
        np.array(owner),
        phi_rad=phi,
        center_rad=centre,
        **common,
    )
    turned = agreed_direction(
        np.array(motion) @ turn.T,
        np.array(force) @ turn.T,
        np.array(free),
        np.array(owner),
        phi_rad=phi @ turn[:2, :2].T,
        center_rad=turn[:2, :2] @ centre,
        **common,
    )
    np.testing.assert_allclose(turned, turn[:2, :2] @ chosen, atol=1e-7)
