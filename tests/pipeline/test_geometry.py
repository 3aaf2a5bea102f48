import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cprim.pipeline.geometry import (
    angle_between_deg,
    angles_to_vectors,
    great_circle_points,
    rotation_to_z,
    vectors_to_angles,
)

finite = st.floats(-1.0, 1.0, allow_nan=False)
vectors = arrays(np.float64, 3, elements=finite).filter(lambda v: np.linalg.norm(v) > 1e-3)


def printed_alg3(theta):
    # Algorithm 3 exactly as printed in the paper.
    s = np.sign(np.arctan2(theta[1], theta[0]))
    r = np.cos(np.hypot(theta[0], theta[1]))
    a = theta[1] / theta[0]
    pz = np.arccos(r)
    px = s * np.sqrt((1 - pz**2) / (1 + a**2))
    return np.array([px, s * a * px, pz])


@seed(1)
@settings(max_examples=300, deadline=None)
@given(vectors)
def test_projection_round_trip_vector(vector):
    unit = vector / np.linalg.norm(vector)
    back = angles_to_vectors(vectors_to_angles(unit))
    np.testing.assert_allclose(back, unit, atol=1e-12)


@seed(2)
@settings(max_examples=300, deadline=None)
@given(st.floats(0.0, np.pi - 1e-6), st.floats(-np.pi, np.pi))
def test_projection_round_trip_angles(rho, gamma):
    theta = rho * np.array([np.cos(gamma), np.sin(gamma)])
    np.testing.assert_allclose(vectors_to_angles(angles_to_vectors(theta)), theta, atol=1e-9)


def test_projection_is_equidistant_from_the_centre():
    # |theta| is the angle from +z.
    rng = np.random.default_rng(0)
    unit = rng.normal(size=(100, 3))
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    rho = np.linalg.norm(vectors_to_angles(unit), axis=1)
    np.testing.assert_allclose(np.degrees(rho), angle_between_deg(unit, [0, 0, 1]), atol=1e-9)


def test_printed_algorithm_3_is_not_the_inverse():
    theta = np.array([0.3, 0.2])
    true = angles_to_vectors(theta)
    printed = printed_alg3(theta)
    assert angle_between_deg(true, printed) > 5.0
    np.testing.assert_allclose(vectors_to_angles(true), theta, atol=1e-12)


@seed(3)
@settings(max_examples=300, deadline=None)
@given(vectors)
def test_rotation_to_z(vector):
    rotation = rotation_to_z(vector)
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(rotation @ (vector / np.linalg.norm(vector)), [0, 0, 1], atol=1e-12)


@pytest.mark.parametrize(
    "vector",
    [[0, 0, -1], [0, 0, 1], [1e-12, 0, -1], [0, -1e-9, -1], [1, 0, 0], [0, 0, -5]],
)
def test_rotation_to_z_poles_and_antiparallel(vector):
    vector = np.asarray(vector, dtype=float)
    rotation = rotation_to_z(vector)
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation @ (vector / np.linalg.norm(vector)), [0, 0, 1], atol=1e-12)


def test_great_circle_points_lie_on_the_arc():
    start = np.array([[1.0, 0.0, 0.0]])
    end = np.array([[0.0, 1.0, 0.0]])
    points = great_circle_points(start, end, 9)[0]
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), 1.0)
    np.testing.assert_allclose(points[:, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.arctan2(points[:, 1], points[:, 0]), np.arange(9) * np.pi / 18)
