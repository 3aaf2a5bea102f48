"""Passivity of the force and the direction against the motion (pipeline.sanity).

Synthetic demonstrations come from the analytic Coulomb teacher (pipeline.synthetic): the
force there is the environment's on the tool, so it does no positive work; negating it,
turning friction along the motion or rotating it into another frame must be refused.
"""

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cprim.pipeline import analyse, learn
from cprim.pipeline.errors import DirectionAgainstMotionError, ImplausibleForceError
from cprim.pipeline.sanity import POSITIVE_WORK_DEG, check_direction, positive_work
from cprim.pipeline.synthetic import rotate_demonstration
from cprim.pipeline.synthetic.sets import funnel_set, groove_set, wall_slide_set
from cprim.pipeline.windows import make_windows
from cprim.schemas import Demonstration, LearningParams

RESIDUAL_N = LearningParams().force_residual_n


def with_force(demo: Demonstration, force_n: np.ndarray) -> Demonstration:
    return demo.model_copy(update={"force_n": force_n})


def test_coulomb_demonstrations_do_no_positive_work():
    for demo in [*funnel_set([0, 90]), *groove_set(), *wall_slide_set(2)]:
        windows = make_windows(demo, LearningParams())
        assert (~windows.free_space).sum() > 10, demo.source
        assert positive_work(windows, RESIDUAL_N).sum() == 0, demo.source
    record = learn(funnel_set([0, 90]))
    assert all(d.n_positive_work == 0 for d in record.evidence.demonstrations)
    codes = {w.code for w in record.evidence.warnings}
    assert not codes & {"force_doubtful", "phases_cut", "direction_against_motion"}


def test_a_negated_force_is_refused_naming_the_file_and_the_convention():
    a, b = funnel_set([0, 90])
    negated = with_force(b, -np.asarray(b.force_n))
    with pytest.raises(ImplausibleForceError) as caught:
        learn([a, negated])
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith("funnel-90deg: the force does positive work on the tool in 100 %")
    assert "it looks negated or in the wrong frame" in message
    assert "force of the environment on the tool" in message
    assert "in the frame of the pose" in message


def test_friction_along_the_motion_is_refused():
    # Sliding along the wall (normal -y) in +x: friction is along -x. Turned along +x, the
    # environment would push the tool forward: the learner gave a direction out of the wall.
    demo = wall_slide_set(1)[0]
    force = np.array(demo.force_n)
    force[:, 0] = np.abs(force[:, 0])
    with pytest.raises(ImplausibleForceError, match=r"wall-0: .* in 100 % of contact windows"):
        learn([with_force(demo, force)])


@pytest.mark.parametrize(("axis", "degrees"), [("x", 90.0), ("x", 180.0), ("y", 180.0)])
def test_a_force_in_another_frame_is_refused(axis, degrees):
    # The funnel's force turned about a horizontal axis (a sensor frame mounted turned):
    # its normal part then points down, into the funnel, along the sliding motion.
    turn = Rotation.from_euler(axis, degrees, degrees=True)
    demos = [with_force(d, turn.apply(np.array(d.force_n))) for d in funnel_set([0, 90])]
    with pytest.raises(ImplausibleForceError, match=r"funnel-0deg: .* in 100 % of contact"):
        learn(demos)


def test_a_turn_about_the_vertical_is_not_seen_by_passivity():
    # A limit, pinned: on a funnel, a force turned about the vertical keeps its vertical
    # part, which dominates the work; the friction that leaned it 14 degrees back now
    # leans it sideways. No window does clearly positive work.
    turn = Rotation.from_euler("z", 90.0, degrees=True)
    for demo in funnel_set([0, 90]):
        windows = make_windows(
            with_force(demo, turn.apply(np.array(demo.force_n))), LearningParams()
        )
        assert positive_work(windows, RESIDUAL_N).sum() == 0


def test_the_threshold_separates_coulomb_friction_from_noise():
    # mu = 0.25 leans the force atan(0.25) = 14 degrees towards -v: far beyond the 5.
    assert np.degrees(np.arctan(0.25)) > 2 * POSITIVE_WORK_DEG
    demo = wall_slide_set(1)[0]
    windows = make_windows(demo, LearningParams())
    contact = ~windows.free_space
    cosine = np.einsum("ij,ij->i", windows.force_n, windows.direction) / np.linalg.norm(
        windows.force_n, axis=1
    )
    lean_deg = np.degrees(np.arcsin(-cosine[contact]))
    assert lean_deg.min() > 2 * POSITIVE_WORK_DEG


def test_a_minority_of_positive_windows_is_not_an_error():
    # A third of the windows negated: learned, with the count in the evidence and a warning.
    demo = wall_slide_set(1)[0]
    force = np.array(demo.force_n)
    third = len(force) // 3
    force[:third] *= -1.0
    result = analyse([with_force(demo, force)])
    evidence = result.record.evidence
    windows = make_windows(demo, LearningParams())
    assert 0 < evidence.demonstrations[0].n_positive_work < 0.5 * (~windows.free_space).sum()
    doubtful = [w.message for w in evidence.warnings if w.code == "force_doubtful"]
    assert len(doubtful) == 1
    assert doubtful[0].startswith("wall-0: the force does positive work on the tool in 3")


def test_direction_against_most_motions_is_refused_and_a_minority_warned():
    down = np.array([0.0, 0.0, -1.0])
    motions = np.array([[0.0, 0.6, -0.8], [0.0, -0.6, -0.8], [0.0, 0.0, 1.0]])
    warnings = check_direction(down, motions, ["a.mcap", "b.mcap", "c.mcap"])
    assert warnings == [
        (
            "the learned direction is 180 deg from the mean motion of c.mcap: it pushes "
            "against that demonstration; check it or remove it"
        )
    ]
    assert check_direction(down, motions[:2], ["a.mcap", "b.mcap"]) == []
    with pytest.raises(DirectionAgainstMotionError, match=r"2 of 3 demonstrations: a.mcap \(143"):
        check_direction(-down, motions, ["a.mcap", "b.mcap", "c.mcap"])


@functools.cache
def wall() -> Demonstration:
    return wall_slide_set(1)[0]


rotations = st.integers(0, 2**32 - 1).map(lambda s: Rotation.random(random_state=s).as_matrix())


@seed(5)
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rotations)
def test_passivity_does_not_depend_on_the_base_frame(rotation):
    # F . v is invariant under a rotation of both: a turned world is accepted, and its
    # negated force refused, whatever the turn.
    turned = rotate_demonstration(wall(), rotation)
    windows = make_windows(turned, LearningParams())
    assert positive_work(windows, RESIDUAL_N).sum() == 0
    negated = with_force(turned, -np.asarray(turned.force_n))
    assert positive_work(make_windows(negated, LearningParams()), RESIDUAL_N).all()
    with pytest.raises(ImplausibleForceError, match=r"wall-0: .* in 100 % of contact windows"):
        learn([negated])
