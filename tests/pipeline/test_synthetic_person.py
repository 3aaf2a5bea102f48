"""The analytic teacher taught by a person's style: the recordings show what the draw says.

Each check measures the recording (``person_checks``), with fixed seeds; statistical checks
use tolerances of four standard deviations of the quantity under the stated model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from person_checks import (
    CONTACT_PAUSE_SPEED_SHARE,
    PAUSE_SPEED_SHARE,
    SLIDING_FORCE_SHARE,
    constant_offset_n,
    free_mean_std_n,
    pause_starts_s,
    pushing_mask,
    spectrum_peak_hz,
    window_speeds_m_s,
)

from cprim.pipeline.synthetic import Cone, FreeSpace, Teacher, demonstrate
from cprim.pipeline.synthetic.hand import pause_levels, push_magnitudes_n
from cprim.pipeline.synthetic.person import HUMAN, PRECISE
from cprim.pipeline.synthetic.sets import DOWN, funnel_set
from cprim.schemas import Demonstration

CONE = Cone(slope_deg=45.0)
#: A sample is on the cone within this (5e-5 m pose noise per axis), free beyond 1 mm.
CONTACT_M = 3e-4
FREE_M = 1e-3
QUIET_SENSOR = {
    "force_noise_n": 0.0,
    "position_noise_m": 0.0,
    "force_bias_n": (0.0, 0.0, 0.0),
    "force_drift_n": 0.0,
    "gravity_residual_n": 0.0,
}


def cut(demo: Demonstration, count: int) -> Demonstration:
    """The first ``count`` samples."""
    return Demonstration(
        frame_id=demo.frame_id,
        pose_t_ns=demo.pose_t_ns[:count],
        position_m=demo.position_m[:count],
        wrench_t_ns=demo.wrench_t_ns[:count],
        force_n=demo.force_n[:count],
    )


def free_demos(count: int, seed: int, duration_s: float = 20.0, **overrides):
    """``count`` human demonstrations in free space, down, with their draws."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        draw = HUMAN.draw(rng)
        teacher = Teacher.from_draw(draw, **overrides)
        demo = demonstrate(FreeSpace(), np.zeros(3), DOWN, teacher, rng, max_duration_s=duration_s)
        yield draw, demo


def funnel_demos(count: int, seed: int, style=HUMAN, **overrides):
    """``count`` human demonstrations down the funnel from 6 cm, with their draws."""
    rng = np.random.default_rng(seed)
    for index in range(count):
        draw = style.draw(rng)
        teacher = Teacher.from_draw(draw, **overrides)
        start = CONE.surface_point_m(0.06, 37.0 * index)
        yield draw, demonstrate(CONE, start, DOWN, teacher, rng, max_duration_s=60.0)


def gaps_m(demo: Demonstration) -> np.ndarray:
    return np.array([CONE.signed_distance_m(p) for p in demo.position_m])


def angle_deg(vectors: np.ndarray, direction: np.ndarray) -> np.ndarray:
    unit = vectors / np.linalg.norm(vectors, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(unit @ direction, -1.0, 1.0)))


# --- the precise preset is the earlier teacher --------------------------------------------


def test_precise_draws_give_the_earlier_teacher_bit_for_bit():
    rng = np.random.default_rng(5)
    for index in range(3):
        draw = PRECISE.draw(rng)
        earlier = Teacher(
            push_n=draw.push_n[0],
            speed_m_s=draw.speed_m_s,
            deviation_deg=draw.wander_deg,
            bias_deg=draw.bias_deg,
        )
        start = CONE.surface_point_m(0.05, 90.0 * index)
        new = demonstrate(CONE, start, DOWN, Teacher.from_draw(draw), np.random.default_rng(index))
        old = demonstrate(CONE, start, DOWN, earlier, np.random.default_rng(index))
        np.testing.assert_array_equal(new.position_m, old.position_m)
        np.testing.assert_array_equal(new.force_n, old.force_n)
        assert draw.push_n[0] == draw.push_n[1]  # a constant push
        # no approach, no retreat: it starts on the surface and ends at the goal
        assert abs(CONE.signed_distance_m(new.position_m[0])) < CONTACT_M
        assert CONE.at_goal(new.position_m[-1], 0.0035)


def test_a_style_set_draws_each_demonstration_and_a_teacher_and_style_conflict():
    demos = funnel_set([0.0, 120.0], seed=2, style=HUMAN)
    first_gaps = [CONE.signed_distance_m(d.position_m[0]) for d in demos]
    assert min(first_gaps) > 0.005  # each starts with an approach
    assert demos[0].duration_s != demos[1].duration_s
    with pytest.raises(ValueError, match="not both"):
        funnel_set([0.0], teacher=Teacher(), style=HUMAN)
    with pytest.raises(ValueError, match="unknown teacher field"):
        Teacher.from_draw(HUMAN.draw(np.random.default_rng(0)), speed=1.0)


# --- the hand ----------------------------------------------------------------------------


def test_push_error_never_exceeds_max_error_and_the_cap_binds():
    rng = np.random.default_rng(11)
    t_s = np.arange(2001) / 100.0
    peaks = []
    for _ in range(60):
        draw = HUMAN.draw(rng)
        directions = Teacher.from_draw(draw).push_directions(DOWN, t_s, rng)
        error = angle_deg(directions, DOWN)
        assert error.max() <= draw.max_error_deg + 1e-9
        peaks.append(error.max())
    # wander + bias reach 22 degrees in some draws: there the cap is what holds
    assert max(peaks) > draw.max_error_deg - 1e-6
    # in a recording: free-space motion follows the push, within the cap
    for draw, demo in free_demos(5, seed=12, duration_s=5.0, position_noise_m=0.0):
        steps = np.diff(demo.position_m[: 5 * 100], axis=0)
        moving = np.linalg.norm(steps, axis=1) > 1e-7
        assert angle_deg(steps[moving], DOWN).max() <= draw.max_error_deg + 1e-6


def test_push_magnitude_spans_its_range_slowly_and_pauses_push_little():
    rng = np.random.default_rng(13)
    t_s = np.arange(3001) / 100.0
    magnitude = push_magnitudes_n(t_s, 3.0, 12.0, rng)
    assert magnitude.min() == pytest.approx(3.0)
    assert magnitude.max() == pytest.approx(12.0)
    # slow: periods of 1-3 s, so its spectrum peaks at 1 Hz or below
    assert spectrum_peak_hz(magnitude[:, None], t_s, 0.1, 20.0) <= 1.0 + 1.0 / 30.0
    np.testing.assert_array_equal(push_magnitudes_n(t_s, 7.0, 7.0, rng), np.full(3001, 7.0))
    levels = pause_levels(t_s, 0.5, (0.3, 1.0), rng)
    paused = levels < 1.0
    assert paused.any()
    assert levels.min() >= 0.0
    assert levels[paused].max() <= 0.2
    np.testing.assert_array_equal(pause_levels(t_s, 0.0, (0.3, 1.0), rng), np.ones(3001))


# --- free space: speed, pauses, sensor offsets ---------------------------------------------


def test_free_space_speed_is_the_drawn_speed():
    speeds = []
    for draw, demo in free_demos(12, seed=21, duration_s=8.0):
        measured = window_speeds_m_s(cut(demo, 801))
        pushing = measured[measured > PAUSE_SPEED_SHARE * draw.speed_m_s]
        assert np.median(pushing) == pytest.approx(draw.speed_m_s, rel=0.01)
        speeds.append(draw.speed_m_s)
    assert min(speeds) >= 0.01
    assert max(speeds) <= 0.05
    assert max(speeds) - min(speeds) > 0.02  # the draws spread over the range


def test_pauses_come_at_the_drawn_rate():
    count, expected = 0, 0.0
    for draw, demo in free_demos(50, seed=22):
        starts, pushing_s = pause_starts_s(cut(demo, 2001), draw.speed_m_s)
        count += len(starts)
        expected += draw.pauses_per_s * pushing_s
    # pauses arrive as a Poisson process over the pushing time: the count's std is sqrt(mean)
    assert expected > 100.0
    assert abs(count - expected) <= 4.0 * math.sqrt(expected), (count, expected)


def test_free_space_force_reads_the_drawn_bias_residual_and_drift():
    about_offset, about_zero, drift, dof = 0.0, 0.0, 0.0, 0
    for draw, demo in free_demos(40, seed=23):
        force = demo.force_n
        # the mean: the constant offset, give or take the drift's mean and the noise
        std_n = free_mean_std_n(draw, demo.duration_s, len(force))
        mean = force.mean(axis=0)
        about_offset += float(np.sum(((mean - constant_offset_n(draw)) / std_n) ** 2))
        about_zero += float(np.sum((mean / std_n) ** 2))
        # the drift: last second minus first second, a random walk's variance
        # drift^2 (T - 4/3 s) / 10 s (the means of the two seconds) plus the noise's
        change = force[-100:].mean(axis=0) - force[:100].mean(axis=0)
        variance = draw.ft_drift_n**2 * (demo.duration_s - 4.0 / 3.0) / 10.0
        variance += 2.0 * draw.force_noise_n**2 / 100.0
        drift += float(np.sum(change**2 / variance))
        dof += 3
    # chi-square sums with `dof` degrees of freedom: mean dof, std sqrt(2 dof)
    tolerance = 4.0 * math.sqrt(2.0 * dof)
    assert abs(about_offset - dof) <= tolerance, (about_offset, dof)
    assert abs(drift - dof) <= tolerance, (drift, dof)
    assert about_zero > dof + 2.0 * tolerance  # the offsets are there, well above chance


# --- the funnel: approach, contact, retreat, force, tremor --------------------------------


def test_approach_and_retreat_are_free_space_around_one_contact():
    for draw, demo in funnel_demos(10, seed=31):
        gap = gaps_m(demo)
        contact = np.abs(gap) < CONTACT_M
        first, last = np.flatnonzero(contact)[[0, -1]]
        assert contact[first : last + 1].all()  # one contact, kept through the pauses
        # the approach starts approach_m back along a push within 65 degrees of the normal
        cos_65 = math.cos(math.radians(65.0))
        assert gap[0] >= cos_65 * draw.approach_m - CONTACT_M
        assert gap[-1] >= cos_65 * draw.retreat_m - CONTACT_M
        assert (gap[:first] > 0).all()
        assert (gap[last + 1 :] > 0).all()
        residual = np.linalg.norm(demo.force_n - constant_offset_n(draw), axis=1)
        free = gap > FREE_M
        assert free[:first].sum() > 10
        assert free[last + 1 :].sum() > 10
        assert residual[free].max() < 1.0


def test_contact_force_follows_the_push_range():
    forces = []
    for draw, demo in funnel_demos(12, seed=32, **QUIET_SENSOR):
        pushing = pushing_mask(demo, CONTACT_PAUSE_SPEED_SHARE * draw.speed_m_s)
        sliding = (np.abs(gaps_m(demo)) < 1e-7) & pushing
        magnitude = np.linalg.norm(demo.force_n[sliding], axis=1)
        low, high = SLIDING_FORCE_SHARE
        assert magnitude.min() >= low * draw.push_n[0] - draw.tremor_n - 1e-9
        assert magnitude.max() <= high * draw.push_n[1] + draw.tremor_n + 1e-9
        forces.extend(magnitude)
    # it varies over the range within and across demonstrations, not about one value
    assert np.percentile(forces, 5) < 4.0
    assert np.percentile(forces, 95) > 7.0


def test_tremor_is_a_peak_of_the_contact_force_spectrum():
    for draw, demo in funnel_demos(12, seed=33):
        pushing = pushing_mask(demo, CONTACT_PAUSE_SPEED_SHARE * draw.speed_m_s)
        sliding = (np.abs(gaps_m(demo)) < CONTACT_M) & pushing
        t_s = demo.wrench_t_ns[sliding] / 1e9
        duration_s = sliding.sum() / 100.0
        assert duration_s > 1.0
        peak_hz = spectrum_peak_hz(demo.force_n[sliding], t_s, 6.0, 25.0)
        assert abs(peak_hz - draw.tremor_hz) <= 1.0 / duration_s, (peak_hz, draw.tremor_hz)


def test_pauses_in_contact_keep_the_tool_on_the_surface_nearly_at_rest():
    pausing = HUMAN.model_copy(update={"pauses_per_s": 1.0})
    slow_s = 0.0
    for draw, demo in funnel_demos(6, seed=34, style=pausing):
        contact = np.abs(gaps_m(demo)) < CONTACT_M
        first, last = np.flatnonzero(contact)[[0, -1]]
        assert contact[first : last + 1].all()
        speed = window_speeds_m_s(demo)[first : last - 20]
        slow_s += float(np.sum(speed < CONTACT_PAUSE_SPEED_SHARE * draw.speed_m_s)) / 100.0
    assert slow_s > 5.0  # the pauses happened, in contact
