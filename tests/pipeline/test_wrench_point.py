"""Referring motion and wrench to a point of the tool (pipeline/wrench_point.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.wrench_point import at_reference_point, torque_about
from cprim.schemas import Demonstration

finite = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(finite, finite, finite).map(np.array)
orientations = st.integers(0, 2**32 - 1).map(lambda s: Rotation.random(random_state=s))


def demonstration(
    rotation: Rotation, origin: np.ndarray, force: np.ndarray, torque: np.ndarray
) -> Demonstration:
    t_ns = np.array([0, 10_000_000], dtype=np.int64)
    quat = np.repeat(rotation.as_quat()[None], 2, axis=0)
    return Demonstration(
        pose_t_ns=t_ns,
        position_m=np.repeat(origin[None], 2, axis=0),
        orientation_xyzw=quat,
        wrench_t_ns=t_ns,
        force_n=np.repeat(force[None], 2, axis=0),
        torque_nm=np.repeat(torque[None], 2, axis=0),
    )


@seed(61)
@settings(max_examples=100, deadline=None)
@given(orientations, vectors, vectors, vectors)
def test_a_force_through_the_point_makes_no_torque_about_it(rotation, origin, point, force):
    # The sensor reads the torque of a force applied at the point: (R p) x f about the origin.
    sensor_torque = np.cross(rotation.apply(point), force)
    referred = at_reference_point(demonstration(rotation, origin, force, sensor_torque), point)
    np.testing.assert_allclose(referred.torque_nm, 0.0, atol=1e-12)
    np.testing.assert_allclose(referred.position_m[0], origin + rotation.apply(point), atol=1e-12)
    np.testing.assert_array_equal(referred.force_n, np.repeat(force[None], 2, axis=0))


@seed(62)
@settings(max_examples=100, deadline=None)
@given(st.tuples(vectors, vectors), st.tuples(vectors, vectors), st.tuples(vectors, vectors))
def test_the_power_of_the_wrench_does_not_depend_on_the_point(wrench, points, motion):
    (torque, force), (a, b), (v_a, omega) = wrench, points, motion
    # f . v_b + tau_b . omega = f . v_a + tau_a . omega, with v_b = v_a + omega x (b - a).
    tau_b = torque_about(torque[None], force[None], a, b)[0]
    v_b = v_a + np.cross(omega, b - a)
    assert force @ v_b + tau_b @ omega == pytest.approx(force @ v_a + torque @ omega, abs=1e-12)


@seed(63)
@settings(max_examples=50, deadline=None)
@given(vectors, vectors, vectors, vectors)
def test_moving_a_torque_and_back_is_the_identity(torque, force, a, b):
    there = torque_about(torque[None], force[None], a, b)
    back = torque_about(there, force[None], b, a)
    np.testing.assert_allclose(back[0], torque, atol=1e-12)


def test_the_tool_origin_leaves_the_demonstration_unchanged():
    demo = demonstration(Rotation.identity(), np.zeros(3), np.ones(3), np.ones(3))
    assert at_reference_point(demo, (0.0, 0.0, 0.0)) is demo


def test_missing_torque_or_orientation_is_named():
    demo = demonstration(Rotation.identity(), np.zeros(3), np.ones(3), np.ones(3))
    no_torque = demo.model_copy(update={"torque_nm": None, "source": "peg.csv"})
    with pytest.raises(InvalidDemonstrationError, match=r"peg.csv: has no torque"):
        at_reference_point(no_torque, (0.0, 0.0, 0.1))
    no_pose = demo.model_copy(update={"orientation_xyzw": None})
    with pytest.raises(InvalidDemonstrationError, match="has no orientation"):
        at_reference_point(no_pose, (0.0, 0.0, 0.1))


@pytest.mark.parametrize("point", [(0.0, 0.1), (0.0, float("inf"), 0.0), "tip"])
def test_a_bad_reference_point_is_named(point):
    demo = demonstration(Rotation.identity(), np.zeros(3), np.ones(3), np.ones(3))
    with pytest.raises(InvalidDemonstrationError, match="reference_point_m"):
        at_reference_point(demo, point)
