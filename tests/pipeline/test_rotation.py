"""Learning the rotation: pipeline/rotation*.py and pipeline/learn_6d.py."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cprim.pipeline import learn
from cprim.pipeline.compliance import fit_line
from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.geometry import angle_between_deg
from cprim.pipeline.learn_6d import analyse_6d, learn_6d
from cprim.pipeline.rotation_axes import fewest_within, hold_compliance, subspace_bic
from cprim.pipeline.synthetic.rotation import (
    TIP_M,
    contact_tilt,
    held,
    rotational_funnel,
    sliding_turn,
)

axes = st.integers(0, 2**32 - 1).map(
    lambda s: Rotation.random(random_state=s).apply([0.0, 0.0, 1.0])
)
points_2d = st.lists(
    st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)), min_size=2, max_size=6
).map(np.array)
SLOW = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}


def rotation_of(demos, point=TIP_M):
    record = learn_6d(demos, reference_point_m=point)
    assert record.rotation is not None
    return record, record.rotation


# --- the axis models ----------------------------------------------------------------------


@seed(71)
@settings(max_examples=100, deadline=None)
@given(points_2d, st.floats(0.001, 0.1))
def test_the_subspace_models_in_two_dimensions_are_the_papers_literal_ones(points, variance):
    # The held orientation keeps the paper's literal models (pipeline/rotation_axes.py says
    # why): in 2-D, error |psi_j| (0 axes), the distance to the weighted total-least-
    # squares line (1 axis), 0 (2 axes); k = 0, 1, 2.
    bic, log_likelihood, _ = subspace_bic(points, variance)
    n = len(points)
    line = fit_line(points / np.sqrt(variance))
    across = points @ np.array([-line[1], line[0]])
    squared = np.stack([np.sum(points**2, axis=1), across**2, np.zeros(n)])
    expected_ll = -n * np.log(2 * np.pi * variance) - np.sum(squared, axis=1) / (2 * variance)
    np.testing.assert_allclose(log_likelihood, expected_ll, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(
        bic, np.arange(3) * np.log(n) - 2 * expected_ll, rtol=1e-9, atol=1e-9
    )


@pytest.mark.parametrize(
    ("points", "expected"),
    [
        (np.zeros((3, 3)), 0),
        (np.array([[0.3, 0.0, 0.0], [0.5, 0.0, 0.0], [0.4, 0.0, 0.0]]), 1),
        (np.array([[0.4, 0.0, 0.0], [0.0, 0.4, 0.0], [0.3, 0.3, 0.0]]), 2),
        (np.array([[0.4, 0.0, 0.0], [0.0, 0.4, 0.0], [0.0, 0.0, 0.4]]), 3),
    ],
)
def test_the_held_axis_count_follows_the_contact_turns(points, expected):
    found, bic, _ = hold_compliance(points, np.zeros(len(points)), 0.0076)
    assert len(found) == expected
    assert len(bic) == 4
    if expected:
        np.testing.assert_allclose(found @ found.T, np.eye(expected), atol=1e-9)


def test_rounding_ties_go_to_fewer_axes():
    assert fewest_within(np.array([3.0, -4.0, -4.0 - 1e-15, -4.0 + 1e-15])) == 1
    assert fewest_within(np.array([3.0, -4.0, -4.1, -4.1])) == 2


# --- synthetic 6-D demonstrations ------------------------------------------------------------


@seed(72)
@settings(max_examples=6, **SLOW)
@given(axes, st.integers(0, 1000))
def test_two_sides_of_a_rotational_funnel_give_the_direction_and_two_axes(axis, data_seed):
    _, rotation = rotation_of(rotational_funnel(axis, (0.0, 90.0), seed=data_seed))
    assert rotation.direction is not None
    assert float(angle_between_deg(np.asarray(rotation.direction), axis)) < 5.0
    assert rotation.n_compliant_axes == 2


@seed(73)
@settings(max_examples=6, **SLOW)
@given(axes, st.integers(0, 1000))
def test_opposite_sides_give_one_axis_across_them(axis, data_seed):
    _, rotation = rotation_of(rotational_funnel(axis, (0.0, 180.0), seed=data_seed))
    assert rotation.direction is not None
    assert float(angle_between_deg(np.asarray(rotation.direction), axis)) < 5.0
    assert rotation.n_compliant_axes == 1
    # The compliant axis is the faces' sideways line: perpendicular to the direction.
    assert abs(float(np.asarray(rotation.compliant_axes[0]) @ axis)) < 0.05


@seed(74)
@settings(max_examples=6, **SLOW)
@given(axes, st.integers(0, 1000))
def test_a_free_turn_gives_the_direction_and_no_axis(axis, data_seed):
    _, rotation = rotation_of(rotational_funnel(axis, (0.0, 90.0), face_deg=90.0, seed=data_seed))
    assert rotation.direction is not None
    assert float(angle_between_deg(np.asarray(rotation.direction), axis)) < 5.0
    assert rotation.n_compliant_axes == 0
    assert rotation.evidence is not None
    assert rotation.evidence.driven_share == 1.0


def test_a_tilt_the_contact_makes_has_no_direction_and_one_axis_along_its_torque():
    _, rotation = rotation_of(contact_tilt())
    assert rotation.direction is None
    assert rotation.n_compliant_axes == 1
    assert (
        float(angle_between_deg(np.asarray(rotation.compliant_axes[0]), np.array([0, -1, 0]))) < 3
    )
    assert [w.code for w in rotation.evidence.warnings] == ["rotation_by_contact"]
    assert rotation.execution.speed_rad_s == 0.0


def test_a_held_orientation_has_no_direction_and_no_axis():
    _, rotation = rotation_of(held())
    assert rotation.direction is None
    assert rotation.n_compliant_axes == 0
    assert [w.code for w in rotation.evidence.warnings] == ["rotation_held"]


# --- the reference point ---------------------------------------------------------------------


def test_a_force_through_the_tip_makes_no_contact_torque_about_it():
    demos = sliding_turn()
    at_tip = analyse_6d(demos, reference_point_m=TIP_M)
    at_origin = analyse_6d(demos, reference_point_m=(0.0, 0.0, 0.0))
    # About the tip every turning window is free space; about the origin, 0.1 m above it,
    # the floor's friction (1.5 N) makes 0.15 N m across the turn: every window is contact.
    assert all(w.free_space.all() for w in at_tip.rotation_windows)
    assert not any(w.free_space.any() for w in at_origin.rotation_windows)
    tip = at_tip.record.rotation
    assert tip.direction is not None
    assert tip.n_compliant_axes == 0
    assert float(angle_between_deg(np.asarray(tip.direction), np.array([0, 0, 1.0]))) < 2.0
    torque = np.concatenate([w.torque_nm for w in at_origin.rotation_windows])
    np.testing.assert_allclose(torque.mean(axis=0), [0.0, 0.15, 0.0], atol=0.01)


def test_a_turn_about_the_tip_does_not_show_as_translation_there():
    # The contact tilts the tool about the tip while the tip moves down: about the tip the
    # translation is straight down; the origin, 0.1 m up the tool, swings sideways as well.
    demos = contact_tilt()
    down = np.array([0.0, 0.0, -1.0])
    at_tip = learn_6d(demos, reference_point_m=TIP_M)
    at_origin = learn_6d(demos, reference_point_m=(0.0, 0.0, 0.0))
    assert float(angle_between_deg(np.asarray(at_tip.direction), down)) < 3.0
    assert float(angle_between_deg(np.asarray(at_origin.direction), down)) > 10.0


def test_at_the_tool_origin_the_translation_is_learn_s():
    demos = sliding_turn()
    record = learn_6d(demos)
    assert record.translational_record() == learn(demos)
    assert record.rotation is not None
    assert record.rotation.reference_point_m == (0.0, 0.0, 0.0)


def test_the_rotational_part_rotates_with_the_world():
    turn = Rotation.from_euler("xyz", [30.0, -50.0, 70.0], degrees=True)
    axis = np.array([0.0, 0.0, 1.0])
    _, base = rotation_of(rotational_funnel(axis, (0.0, 180.0)))
    _, turned = rotation_of(rotational_funnel(turn.apply(axis), (0.0, 180.0)))
    expected = turn.apply(np.asarray(base.direction))
    assert float(angle_between_deg(np.asarray(turned.direction), expected)) < 1.0
    assert turned.n_compliant_axes == base.n_compliant_axes


# --- errors ---------------------------------------------------------------------------------


def test_demonstrations_without_torque_give_no_rotational_part():
    demos = [d.model_copy(update={"torque_nm": None}) for d in held()]
    assert learn_6d(demos).rotation is None
    with pytest.raises(InvalidDemonstrationError, match="no demonstration has orientations"):
        learn_6d([d.model_copy(update={"orientation_xyzw": None}) for d in demos], None, TIP_M)


def test_a_mix_of_demonstrations_with_and_without_torque_is_refused():
    first, second = held()
    with pytest.raises(InvalidDemonstrationError, match=r"held-1: no orientation or no torque"):
        learn_6d([first, second.model_copy(update={"torque_nm": None})])
