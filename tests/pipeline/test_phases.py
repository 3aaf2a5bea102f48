"""Recordings that hold several motions: phases, the primitive among them, what is cut.

The recordings are built here from piecewise motions and the force a passive environment
gives: a springy surface (z = 0, stiffness 800 N/m, Coulomb friction mu = 0.25) that the
tool presses into while sliding along +x, then lets go of; free space around it.
"""

import numpy as np
import pytest

from cprim.pipeline import analyse
from cprim.pipeline.errors import AmbiguousPhasesError, EmptyIntersectionError
from cprim.pipeline.geometry import angle_between_deg
from cprim.pipeline.phases import choose_primitive, split_phases
from cprim.pipeline.synthetic.sets import free_space_set, funnel_set
from cprim.pipeline.windows import make_windows
from cprim.schemas import Demonstration, LearningParams

RATE_HZ = 100.0
STIFFNESS_N_M = 800.0
MU = 0.25

RESIDUAL_N = LearningParams().force_residual_n


def recording(velocities_m_s, durations_s, source, start_z_m, seed=0):
    """Piecewise-constant velocities from ``(0, 0, start_z_m)``; the springy surface's force."""
    rng = np.random.default_rng(seed)
    steps = [
        np.tile(v, (round(d * RATE_HZ), 1))
        for v, d in zip(velocities_m_s, durations_s, strict=True)
    ]
    velocity = np.vstack(steps)
    position = np.vstack([np.zeros(3), np.cumsum(velocity / RATE_HZ, axis=0)])
    position[:, 2] += start_z_m
    velocity = np.vstack([velocity, velocity[-1:]])
    depth = np.maximum(-position[:, 2], 0.0)
    normal_n = STIFFNESS_N_M * depth
    tangential = velocity * np.array([1.0, 1.0, 0.0])
    speed = np.linalg.norm(tangential, axis=1, keepdims=True)
    friction = -MU * normal_n[:, None] * tangential / np.maximum(speed, 1e-12)
    force = friction + normal_n[:, None] * np.array([0.0, 0.0, 1.0])
    t_ns = np.round(np.arange(len(position)) * 1e9 / RATE_HZ).astype(np.int64)
    return Demonstration(
        frame_id="base",
        source=source,
        pose_t_ns=t_ns,
        position_m=position + rng.normal(0.0, 5e-5, position.shape),
        wrench_t_ns=t_ns.copy(),
        force_n=force + rng.normal(0.0, 0.1, force.shape),
    )


def press_and_release(source="press.mcap", seed=0):
    """Down through free space onto the surface, press in while sliding, let go, lift off."""
    return recording(
        [(0.0, 0.0, -0.03), (0.03, 0.0, -0.006), (0.03, 0.0, 0.012), (0.0, 0.0, 0.03)],
        [1.0, 2.0, 1.0, 1.0],
        source,
        0.03,
        seed,
    )


def test_a_press_is_learned_with_its_lead_in_and_its_release_and_lift_off_are_cut():
    demo = press_and_release()
    result = analyse([demo])
    evidence = result.record.evidence.demonstrations[0]
    # The way down onto the surface is within 70 degrees of the press (pipeline.phases
    # LEAD_IN_MAX_DEG): the hand bringing the tool along the motion, kept. The release
    # starts at 3.0 s and the lift-off at 4.0 s, to the window.
    assert [c.reason for c in evidence.cut] == ["release", "lead_out"]
    release, lead_out = evidence.cut
    assert evidence.used_start_ns == 0
    assert release.start_ns == evidence.used_end_ns == pytest.approx(3.0e9, abs=0.2e9)
    assert release.end_ns == pytest.approx(4.0e9, abs=0.2e9)
    assert lead_out.end_ns == pytest.approx(5.0e9, abs=0.2e9)
    # The primitive is the press: its direction lies between the pressing slide and the
    # push (-F), in their plane, into the surface and forward.
    press = np.array([0.03, 0.0, -0.006]) / np.linalg.norm([0.03, 0.0, -0.006])
    push = np.array([MU, 0.0, -1.0]) / np.linalg.norm([MU, 0.0, -1.0])
    direction = np.asarray(result.record.direction)
    assert abs(direction[1]) < np.sin(np.radians(3.0))
    spread = angle_between_deg(press, push)
    assert angle_between_deg(direction, press) < spread
    assert angle_between_deg(direction, push) < spread
    (warning,) = [w.message for w in result.record.evidence.warnings if w.code == "phases_cut"]
    assert warning.startswith("press.mcap: learned from 0.00-3.")
    assert "(release: the surface gives back stored energy)" in warning
    assert result.record.provenance.sources[0].start_ns == evidence.used_start_ns


def test_without_the_cut_the_release_would_break_passivity():
    windows = make_windows(press_and_release(), LearningParams())
    phases = split_phases(windows, 0.2, RESIDUAL_N)
    assert [p.kind for p in phases] == ["free", "contact", "release", "free"]


def test_a_negated_press_is_not_taken_for_a_release():
    # Negated, the press does positive work with nothing stored before it: no release.
    demo = press_and_release()
    negated = demo.model_copy(update={"force_n": -np.asarray(demo.force_n)})
    windows = make_windows(negated, LearningParams())
    kinds = [p.kind for p in split_phases(windows, 0.2, RESIDUAL_N)]
    assert "release" not in kinds


def test_strokes_back_and_forth_name_the_spans_and_how_to_cut():
    demo = recording(
        [(0.0, 0.0, -0.03), (0.03, 0.0, 0.0), (-0.03, 0.0, 0.0)],
        [0.5, 2.0, 2.0],
        "strokes.mcap",
        0.01,
    )
    with pytest.raises(AmbiguousPhasesError) as caught:
        analyse([demo])
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith("strokes.mcap: it holds motions in opposite directions")
    # The window at the turn moves less than 1 mm and is dropped.
    assert "0.40-2.40 s (10 windows) along (+1.00" in message
    assert "2.60-4.40 s (9 windows) along (-1.00" in message
    assert message.endswith("cprim learn strokes.mcap@0.40:2.40")


def test_a_short_stroke_back_at_the_end_is_cut_as_lead_out():
    demo = recording(
        [(0.0, 0.0, -0.03), (0.03, 0.0, 0.0), (-0.03, 0.0, 0.0)],
        [0.5, 3.0, 0.6],
        "back.mcap",
        0.01,
    )
    windows = make_windows(demo, LearningParams())
    choice = choose_primitive(windows, split_phases(windows, 0.2, RESIDUAL_N), "back.mcap", 0, 0.2)
    assert [reason for _, _, reason in choice.cut] == ["lead_in", "lead_out"]
    assert choice.cut[1][:2] == (3_600_000_000, 4_000_000_000)


def test_a_free_space_recording_is_one_motion():
    result = analyse(free_space_set(2))
    assert all(not d.cut for d in result.record.evidence.demonstrations)


def test_a_funnel_recording_is_kept_whole():
    result = analyse(funnel_set([0, 90]))
    for evidence, windows in zip(
        result.record.evidence.demonstrations, result.windows, strict=True
    ):
        assert evidence.cut == []
        assert (evidence.used_start_ns, evidence.used_end_ns) == (
            windows.start_ns_total,
            windows.end_ns_total,
        )


def test_constraints_that_do_not_intersect_name_the_files_and_spans():
    down = free_space_set(1)[0].model_copy(update={"source": "down.csv"})
    side = free_space_set(1, seed=1, direction=np.array([1.0, 0.0, 0.0]))[0]
    side = side.model_copy(update={"source": "side.csv"})
    with pytest.raises(EmptyIntersectionError) as caught:
        analyse([down, side])
    message = str(caught.value)
    assert "do not intersect" in message
    assert "windows outside the consensus: " in message
    named = message.split("windows outside the consensus: ")[1]
    assert ("down.csv 0.00-3.00 s" in named) != ("side.csv 0.00-3.00 s" in named)


def test_a_free_space_motion_and_a_shorter_lift_off_learn_the_motion():
    # High above the surface (no contact): 2.6 s down, 1.6 s back up, as a person lifts
    # the tool away. Without contact the longer motion is the primitive.
    demo = recording([(0.0, 0.0, -0.02), (0.0, 0.0, 0.02)], [2.6, 1.6], "free.mcap", 1.0)
    record = analyse([demo]).record
    assert record.direction[2] < -0.9
    assert [c.reason for c in record.evidence.demonstrations[0].cut] == ["lead_out"]


def test_free_space_strokes_of_equal_length_are_undecided():
    demo = recording([(0.0, 0.0, -0.02), (0.0, 0.0, 0.02)], [2.0, 2.0], "free.mcap", 1.0)
    with pytest.raises(AmbiguousPhasesError, match=r"free\.mcap: it holds motions in opposite"):
        analyse([demo])


def test_a_push_eased_between_contacts_is_cut_and_the_lead_in_stays():
    # Down onto the surface at 60 degrees from the slide (1 s), then a slide along +x
    # pressed 5 mm in (4 N); from 2.0 to 2.6 s the hand eases to a fifth of the push: the
    # tool stays on the surface (its motion is the surface's), below contact_force_n. Those
    # windows are not free-space evidence of the desired direction: taken as such they
    # would admit only directions within alpha of the slide, excluding the desired one
    # pressed into the surface.
    demo = recording([(0.02, 0.0, -0.035), (0.03, 0.0, 0.0)], [1.0, 3.0], "slide.mcap", 0.03)
    eased = (demo.wrench_t_ns >= 2.0e9) & (demo.wrench_t_ns < 2.6e9)
    force = demo.force_n.copy()
    force[eased] *= 0.2
    demo = demo.model_copy(update={"force_n": force})
    evidence = analyse([demo]).record.evidence.demonstrations[0]
    assert [c.reason for c in evidence.cut] == ["eased"]
    (cut,) = evidence.cut
    assert cut.start_ns == pytest.approx(2.0e9, abs=0.2e9)
    assert cut.end_ns == pytest.approx(2.6e9, abs=0.2e9)
    assert evidence.used_start_ns == 0  # the way down is the primitive's free-space part


def test_free_windows_after_the_last_contact_are_a_lead_out_not_eased():
    demo = recording([(0.02, 0.0, -0.035), (0.03, 0.0, 0.0)], [1.0, 3.0], "slide.mcap", 0.03)
    late = demo.wrench_t_ns >= 3.4e9
    force = demo.force_n.copy()
    force[late] *= 0.2
    evidence = analyse([demo.model_copy(update={"force_n": force})]).record.evidence
    assert [c.reason for c in evidence.demonstrations[0].cut] == ["lead_out"]


def hole_recording(withdrawal_m_s, source="peg.mcap"):
    """Down through free space, into a hole, out: inside, a side wall presses 3 N along +x
    and rubs (mu = 0.25) against the motion.

    The withdrawal rubs the wall too and is 1.5 times as long as the insertion: by length
    and contact alone it would be the primitive, or the two undecided.
    """
    rng = np.random.default_rng(3)
    parts = [((0.0, 0.0, -0.02), 1.0, 0.0), ((0.0, 0.0, -0.01), 2.0, 3.0)]
    parts.append((withdrawal_m_s, 3.0, 3.0))
    velocity = np.vstack([np.tile(v, (round(d * RATE_HZ), 1)) for v, d, _ in parts])
    rub = np.concatenate([np.full(round(d * RATE_HZ), f) for _, d, f in parts])
    position = np.vstack([np.zeros(3), np.cumsum(velocity / RATE_HZ, axis=0)])
    velocity = np.vstack([velocity, velocity[-1:]])
    rub = np.append(rub, rub[-1])
    unit = velocity / np.linalg.norm(velocity, axis=1, keepdims=True)
    force = rub[:, None] * (np.array([1.0, 0.0, 0.0]) - MU * unit)
    t_ns = np.round(np.arange(len(position)) * 1e9 / RATE_HZ).astype(np.int64)
    return Demonstration(
        frame_id="base",
        source=source,
        pose_t_ns=t_ns,
        position_m=position + rng.normal(0.0, 5e-5, position.shape),
        wrench_t_ns=t_ns.copy(),
        force_n=force + rng.normal(0.0, 0.1, force.shape),
    )


def test_a_withdrawal_back_the_way_the_approach_came_is_a_lead_out():
    # Pulled back out along the approach, a little askew (30 degrees, within 2 alpha): the
    # insertion is the primitive, the longer withdrawal is cut after it.
    askew = 0.01 * np.array([0.0, np.sin(np.radians(30.0)), np.cos(np.radians(30.0))])
    result = analyse([hole_recording(tuple(askew))])
    evidence = result.record.evidence.demonstrations[0]
    assert [c.reason for c in evidence.cut] == ["lead_out"]
    assert evidence.cut[0].start_ns == pytest.approx(3.0e9, abs=0.2e9)
    # Learned from the insertion: down, leaning into the wall's push by less than alpha.
    assert angle_between_deg(np.asarray(result.record.direction), np.array([0, 0, -1.0])) < 20.0


def test_a_way_out_across_the_approach_is_not_a_withdrawal():
    # 50 degrees from the reversed approach (more than 2 alpha): a stroke back, undecided.
    across = 0.01 * np.array([0.0, np.sin(np.radians(130.0)), -np.cos(np.radians(130.0))])
    with pytest.raises(AmbiguousPhasesError):
        analyse([hole_recording(tuple(across))])
