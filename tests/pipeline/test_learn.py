"""The whole method on analytic scenes with ground truth (Coulomb friction, mu = 0.25).

Tolerances. The teacher's push wanders by up to 3 degrees; the learned direction is the
Chebyshev centre of Phi, which any direction within the margin would also satisfy, so the
error against the scene's symmetry axis is bounded by how symmetric the demonstrations are,
not by alpha. We allow 5 degrees for two demonstrations (the paper's E1 goal for this
project) and 2 degrees where the scene is mirror-symmetric and the noise small.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cprim.pipeline import analyse, learn
from cprim.pipeline.errors import EmptyIntersectionError, InvalidDemonstrationError
from cprim.pipeline.geometry import angle_between_deg, normalize
from cprim.pipeline.synthetic import Teacher, rotate_demonstration
from cprim.pipeline.synthetic.sets import DOWN, WALL_PUSH
from cprim.pipeline.synthetic.sets import free_space_set as free_space
from cprim.pipeline.synthetic.sets import funnel_set as funnel
from cprim.pipeline.synthetic.sets import groove_set as groove
from cprim.pipeline.synthetic.sets import wall_slide_set as wall_slide
from cprim.schemas import LearningParams, PolygonMode

QUIET = Teacher(deviation_deg=0.0, force_noise_n=0.0, position_noise_m=0.0)


def angle_to(record, truth):
    return float(angle_between_deg(np.asarray(record.direction), np.asarray(truth)))


def test_free_space_gives_no_axes():
    record = learn(free_space(2))
    assert record.n_compliant_axes == 0
    assert angle_to(record, DOWN) < 3.0


def test_groove_from_both_walls_gives_one_axis_across():
    record = learn(groove())
    assert record.n_compliant_axes == 1
    assert abs(record.compliant_axes[0][1]) > np.cos(np.radians(3.0))  # along y, across
    assert angle_to(record, DOWN) < 2.0


def test_symmetric_groove_gives_the_symmetric_answer():
    # Mirror-symmetric demonstrations: Phi is elongated across the groove and any point of
    # a segment is a Chebyshev centre; the tie-break must give straight down.
    result = analyse(groove(teacher=QUIET))
    assert angle_to(result.record, DOWN) < 1e-3
    assert result.margin_rad > np.radians(15.0)


def test_funnel_from_perpendicular_sides_gives_two_axes():
    record = learn(funnel([0, 90]))
    assert record.n_compliant_axes == 2
    assert angle_to(record, DOWN) < 5.0


def test_funnel_from_four_sides():
    record = learn(funnel([0, 90, 180, 270], seed=3))
    assert record.n_compliant_axes == 2
    assert angle_to(record, DOWN) < 2.0


def test_sliding_along_one_wall_gives_one_axis_in_the_plane_of_motion():
    result = analyse(wall_slide(2))
    record = result.record
    assert record.n_compliant_axes == 1
    axis = np.asarray(record.compliant_axes[0])
    motion = np.array([1.0, 0.0, 0.0])
    # The axis lies in the plane of the motion and the push (normal z), across the direction.
    assert abs(axis[2]) < np.sin(np.radians(3.0))
    assert abs(axis @ record.direction) < 1e-9
    # The direction is a valid push: between the motion and the push within alpha.
    d = np.asarray(record.direction)
    assert angle_to(record, motion) <= angle_between_deg(motion, WALL_PUSH) + 20.0 + 1.0
    assert abs(d[2]) < np.sin(np.radians(20.0))


def test_corner_polygons_learn_the_same_scenes():
    # The paper's four-corner polygons replace the curved (great-circle) edges by chords,
    # which shifts Phi: on this funnel pair the error is 5.1 degrees against 1.2 with arcs
    # (bench/learn_speed.py compares the two). The option must still find the same model.
    params = LearningParams(polygon=PolygonMode.CORNERS)
    assert learn(groove(), params).n_compliant_axes == 1
    corners = learn(funnel([0, 90]), params)
    arcs = learn(funnel([0, 90]))
    assert corners.n_compliant_axes == 2
    assert angle_to(arcs, DOWN) < angle_to(corners, DOWN) < 8.0


def test_record_evidence_and_execution():
    record = learn(funnel([0, 90]))
    evidence = record.evidence
    assert evidence.n_demonstrations == 2
    assert 0 < evidence.n_inliers <= evidence.n_windows
    assert evidence.margin_rad > 0
    assert np.argmin(evidence.bic) == record.n_compliant_axes
    assert len(evidence.feasible_region_rad) >= 3
    assert [d.source for d in evidence.demonstrations] == ["funnel-0deg", "funnel-90deg"]
    execution = record.execution
    assert 0.01 < execution.speed_m_s < 0.06
    # Demonstrations start 6 cm from the axis on a 45-degree wall: about 8.5 cm of travel.
    assert execution.travel_m == pytest.approx(0.06 * np.sqrt(2), rel=0.1)
    assert record.provenance.params == LearningParams()


def test_one_approach_direction_is_warned_about():
    record = learn(funnel([0, 5]))
    codes = [w.code for w in record.evidence.warnings]
    assert "single_approach" in codes


def test_a_disagreeing_demonstration_is_named():
    # Two good funnel demonstrations and one pushing sideways along a wall.
    demos = [*funnel([0, 90, 180]), *wall_slide(1)]
    record = learn(demos)
    messages = [w.message for w in record.evidence.warnings if w.code == "demonstration_disagrees"]
    assert len(messages) == 1
    assert "demonstration 4" in messages[0]


def test_opposite_demonstrations_are_an_error():
    up = free_space(1, direction=-DOWN, teacher=QUIET)
    with pytest.raises(EmptyIntersectionError, match="opposite"):
        learn([*free_space(1, teacher=QUIET), *up])
    # At right angles: the cones of the two never meet, half the windows each, no majority.
    sideways = free_space(1, seed=1, direction=np.array([1.0, 0.0, 0.0]))
    with pytest.raises(EmptyIntersectionError, match="do not intersect"):
        learn([*free_space(1), *sideways])


def test_contradicting_demonstrations_are_an_error():
    sideways = free_space(1, direction=normalize(np.array([1.0, 0.0, -0.2])))
    with pytest.raises(EmptyIntersectionError, match="do not intersect"):
        learn([*free_space(1), *sideways], LearningParams(min_inlier_fraction=0.9))


def test_frames_must_agree():
    a, b = free_space(2)
    with pytest.raises(InvalidDemonstrationError, match="different frames"):
        learn([a, b.model_copy(update={"frame_id": "world"})])


def test_no_demonstrations():
    with pytest.raises(InvalidDemonstrationError, match="no demonstrations"):
        learn([])


rotations = st.integers(0, 2**32 - 1).map(lambda s: Rotation.random(random_state=s).as_matrix())


@seed(21)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rotations)
def test_the_primitive_rotates_with_the_world(rotation):
    # Rotating every input by Q rotates the direction and the axes by Q. The vote grid is
    # aligned with the projection frame, whose roll about its centre is not equivariant, so
    # the inlier set can change at polygon edges; on these clean scenes it does not, and the
    # answer agrees to numerical precision (we allow 0.1 degree).
    for demos in (funnel([0, 90], teacher=QUIET), groove(teacher=QUIET)):
        base = learn(demos)
        turned = learn([rotate_demonstration(d, rotation) for d in demos])
        expected = rotation @ np.asarray(base.direction)
        assert float(angle_between_deg(np.asarray(turned.direction), expected)) < 0.1
        assert turned.n_compliant_axes == base.n_compliant_axes
        span = np.asarray(turned.compliant_axes).reshape(-1, 3)
        base_span = (rotation @ np.asarray(base.compliant_axes).reshape(-1, 3).T).T
        np.testing.assert_allclose(span.T @ span, base_span.T @ base_span, atol=2e-3)
