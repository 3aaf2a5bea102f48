"""The MuJoCo cell's teacher taught by a person's style: the recordings show what the draw says.

Real MuJoCo, fixed seeds; the checks on the recordings are ``person_checks``'s, as for the
analytic teacher (``tests/pipeline/test_synthetic_person.py``); statistical checks use four
standard deviations of the quantity under the stated model. Also: the precise preset is the
earlier teacher, ``--teacher`` on the command line, and the simulated robot's teach events
bracket the approach, the stroke and the retreat.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from harness.launch import free_port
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
from pydantic import ValidationError
from typer.testing import CliRunner

from cprim.pipeline.logs import read_demonstration
from cprim.pipeline.synthetic.person import HUMAN, PRECISE
from cprim.schemas import Demonstration
from cprim.services.cli import app
from cprim.services.errors import InvalidArgumentError
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import (
    STYLED_MAX_DURATION_S,
    CellParams,
    RobotParams,
    SensorParams,
    StyledTeacher,
    TeacherParams,
    choose_teacher,
)
from cprim.services.sim.robot import SimRobot
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.session import record_demonstrations
from cprim.services.sim.teacher import DemonstrationRun, Lesson, demonstrate

QUIET = SensorParams(force_noise_n=0.0, position_noise_m=0.0)
#: A sample is in contact when the tool penetrates (MuJoCo's soft contact: 0.05-0.7 mm
#: pressed with 1-10 N), free beyond 1 mm.
FREE_M = 1e-3


def cell_of(scene_name: str) -> Cell:
    return Cell(build_scene(scene_name), CellParams())


def gaps_m(cell: Cell, position_m: np.ndarray) -> np.ndarray:
    """Distance of the tool's surface to the nearest plate plane at each sample, metres."""
    scene = cell.scene
    normals = np.array([plate.normal for plate in scene.plates])
    offsets = np.array([plate.offset_m for plate in scene.plates])
    return (position_m @ normals.T - offsets).min(axis=1) - scene.tool_radius_m


def human_runs(cell: Cell, count: int, seed: int, *, style=HUMAN, quiet: bool = False, **limits):
    """``count`` demonstrations from the scene's spread-out starts, with their draws."""
    rng = np.random.default_rng(seed)
    runs = []
    for start in cell.scene.demonstration_starts_m(count):
        draw = style.draw(rng)
        teacher = TeacherParams.from_draw(draw, **limits)
        sensor = QUIET if quiet else SensorParams.from_draw(draw)
        runs.append((draw, demonstrate(cell, start, rng, teacher=teacher, sensor=sensor)))
    return runs


def stroke_end_index(run: DemonstrationRun) -> int:
    """The sample where the stroke ended (noise-free positions)."""
    at_end = (run.demonstration.position_m == run.end_m).all(axis=1)
    return int(np.flatnonzero(at_end)[0])


def cut(demo: Demonstration, count: int) -> Demonstration:
    return Demonstration(
        frame_id=demo.frame_id,
        pose_t_ns=demo.pose_t_ns[:count],
        position_m=demo.position_m[:count],
        wrench_t_ns=demo.wrench_t_ns[:count],
        force_n=demo.force_n[:count],
    )


@pytest.fixture(scope="module")
def funnel() -> Cell:
    return cell_of("funnel")


@pytest.fixture(scope="module")
def funnel_runs(funnel):
    return human_runs(funnel, 8, seed=8, max_duration_s=60.0)


@pytest.fixture(scope="module")
def pausing_runs(funnel):
    """Noise-free recordings of a person who pauses about once a second."""
    pausing = HUMAN.model_copy(update={"pauses_per_s": 1.0})
    return human_runs(funnel, 6, seed=9, style=pausing, quiet=True, max_duration_s=60.0)


# --- the precise preset is the earlier teacher --------------------------------------------


def test_precise_draws_are_the_earlier_teacher_and_sensor(funnel):
    rng = np.random.default_rng(3)
    starts = funnel.scene.demonstration_starts_m(2)
    for index, start in enumerate(starts):
        draw = PRECISE.draw(rng)
        assert SensorParams.from_draw(draw) == SensorParams()
        earlier = TeacherParams(
            push_n=draw.push_n[0],
            speed_m_s=draw.speed_m_s,
            deviation_deg=draw.wander_deg,
            bias_deg=draw.bias_deg,
        )
        drawn = TeacherParams.from_draw(draw)
        assert drawn.push_max_n is None
        assert (drawn.approach_m, drawn.retreat_m, drawn.tremor_n, drawn.pauses_per_s) == (0,) * 4
        new = demonstrate(funnel, start, np.random.default_rng(index), teacher=drawn)
        old = demonstrate(funnel, start, np.random.default_rng(index), teacher=earlier)
        np.testing.assert_array_equal(new.demonstration.force_n, old.demonstration.force_n)
        np.testing.assert_array_equal(new.demonstration.position_m, old.demonstration.position_m)
        quiet = demonstrate(funnel, start, rng, teacher=drawn, sensor=QUIET)
        np.testing.assert_array_equal(quiet.demonstration.position_m[0], start)  # no approach
        np.testing.assert_array_equal(quiet.demonstration.position_m[-1], quiet.end_m)  # no retreat


def test_the_push_schedule_stays_within_max_error_and_the_retreat_pulls_back(funnel):
    rng = np.random.default_rng(4)
    down = np.array([0.0, 0.0, -1.0])
    start = funnel.scene.demonstration_starts_m(1)[0]
    for _ in range(20):
        draw = HUMAN.draw(rng)
        lesson = Lesson(funnel, start, rng, teacher=TeacherParams.from_draw(draw), rate_hz=100.0)
        direction = lesson.schedule.direction
        error_deg = np.degrees(np.arccos(np.clip(direction @ down, -1.0, 1.0)))
        assert error_deg.max() <= draw.max_error_deg + 1e-9
        lift = lesson.schedule.forces_n(-1.0)
        assert (lift @ down <= 0.0).all()  # the retreat pulls up
        np.testing.assert_allclose(lesson.reset_m, start - draw.approach_m * direction[0])


# --- free space: speed, pauses, sensor offsets ---------------------------------------------


def test_free_space_speed_pauses_and_sensor_offsets():
    cell = cell_of("free")
    runs = human_runs(cell, 24, seed=7, max_duration_s=20.0)
    pauses, expected = 0, 0.0
    about_offset, about_zero, drift, dof = 0.0, 0.0, 0.0, 0
    for draw, run in runs:
        demo = run.demonstration
        stroke = cut(demo, 2001)  # the 20 s before the retreat
        measured = window_speeds_m_s(stroke)
        pushing = measured[measured > PAUSE_SPEED_SHARE * draw.speed_m_s]
        assert np.median(pushing) == pytest.approx(draw.speed_m_s, rel=0.01)
        starts, pushing_s = pause_starts_s(stroke, draw.speed_m_s)
        pauses += len(starts)
        expected += draw.pauses_per_s * pushing_s
        force = demo.force_n
        std_n = free_mean_std_n(draw, demo.duration_s, len(force))
        mean = force.mean(axis=0)
        about_offset += float(np.sum(((mean - constant_offset_n(draw)) / std_n) ** 2))
        about_zero += float(np.sum((mean / std_n) ** 2))
        change = force[-100:].mean(axis=0) - force[:100].mean(axis=0)
        variance = draw.ft_drift_n**2 * (demo.duration_s - 4.0 / 3.0) / 10.0
        variance += 2.0 * draw.force_noise_n**2 / 100.0
        drift += float(np.sum(change**2 / variance))
        dof += 3
    # a Poisson count over the pushing time; chi-square sums with `dof` degrees of freedom
    assert abs(pauses - expected) <= 4.0 * math.sqrt(expected), (pauses, expected)
    tolerance = 4.0 * math.sqrt(2.0 * dof)
    assert abs(about_offset - dof) <= tolerance, (about_offset, dof)
    assert abs(drift - dof) <= tolerance, (drift, dof)
    assert about_zero > dof + 2.0 * tolerance


# --- the funnel: approach, contact, retreat, force, tremor, pauses ------------------------


def test_approach_and_retreat_are_free_space_around_one_contact(funnel, funnel_runs):
    cos_65 = math.cos(math.radians(65.0))
    for draw, run in funnel_runs:
        demo = run.demonstration
        gap = gaps_m(funnel, demo.position_m)
        first, last = np.flatnonzero(gap < 0.0)[[0, -1]]
        assert gap[0] >= cos_65 * draw.approach_m - 5e-4
        assert gap[-1] >= cos_65 * draw.retreat_m - 5e-4
        residual = np.linalg.norm(demo.force_n - constant_offset_n(draw), axis=1)
        free = gap > FREE_M
        assert free[:first].sum() > 10
        assert free[last + 1 :].sum() > 10
        assert residual[free].max() < 1.0
        assert run.distance_to_goal_m < TeacherParams().goal_radius_m  # the stroke got there


def test_tremor_is_a_peak_of_the_contact_force_spectrum(funnel, funnel_runs):
    for draw, run in funnel_runs:
        demo = run.demonstration
        pushing = pushing_mask(demo, CONTACT_PAUSE_SPEED_SHARE * draw.speed_m_s)
        sliding = (gaps_m(funnel, demo.position_m) < 0.0) & pushing
        duration_s = sliding.sum() / 100.0
        assert duration_s > 1.0
        t_s = demo.wrench_t_ns[sliding] / 1e9
        peak_hz = spectrum_peak_hz(demo.force_n[sliding], t_s, 6.0, 25.0)
        assert abs(peak_hz - draw.tremor_hz) <= 1.0 / duration_s, (peak_hz, draw.tremor_hz)


def test_contact_force_follows_the_push_range_and_pauses_keep_contact(funnel, pausing_runs):
    forces, slow_s = [], 0.0
    for draw, run in pausing_runs:
        demo = run.demonstration
        gap = gaps_m(funnel, demo.position_m)
        end = stroke_end_index(run)
        contact = gap < 0.0
        first = int(np.flatnonzero(contact)[0])
        assert contact[first : end + 1].all()  # kept through every pause
        speed = window_speeds_m_s(demo)[first : end - 20]
        slow_s += float(np.sum(speed < CONTACT_PAUSE_SPEED_SHARE * draw.speed_m_s)) / 100.0
        stroke = np.zeros(len(gap), bool)
        stroke[first + 1 : end] = True  # the first sample's force is a partial period's
        sliding = stroke & pushing_mask(demo, CONTACT_PAUSE_SPEED_SHARE * draw.speed_m_s)
        magnitude = np.linalg.norm(demo.force_n[sliding], axis=1)
        low, high = SLIDING_FORCE_SHARE
        assert magnitude.min() >= low * draw.push_n[0] - draw.tremor_n
        assert magnitude.max() <= high * draw.push_n[1] + draw.tremor_n
        forces.extend(magnitude)
    assert slow_s > 5.0  # the pauses happened, in contact
    assert np.percentile(forces, 5) < 4.0
    assert np.percentile(forces, 95) > 7.0


# --- the command line and the robot --------------------------------------------------------


@pytest.mark.parametrize("teacher", [["--teacher", "human"], []], ids=["human", "default"])
def test_cprim_sim_demonstrate_teacher_human_records_approach_and_retreat(tmp_path, teacher):
    # The person-like teacher is the default (issue 10): without --teacher, the same.
    result = CliRunner().invoke(
        app,
        [
            *("sim", "demonstrate", "--scene", "groove", "--out", str(tmp_path)),
            *("--count", "1", *teacher, "--seed", "2"),
        ],
    )
    assert result.exit_code == 0, (result.stdout, result.stderr)
    demo = read_demonstration(tmp_path / "groove-00.mcap").demonstration
    cell = cell_of("groove")
    gap = gaps_m(cell, demo.position_m)
    assert gap[0] > 0.005
    assert gap[-1] > 0.005
    assert (gap < 0.0).any()


def test_choose_teacher_human_takes_explicit_values_over_the_draw():
    teacher, sensor = choose_teacher(
        "human", {"push_n": 6.0, "goal_radius_m": None}, {"rate_hz": 200.0, "force_noise_n": None}
    )
    assert isinstance(teacher, StyledTeacher)
    assert sensor is None
    drawn, drawn_sensor = teacher.draw(np.random.default_rng(0))
    assert (drawn.push_n, drawn.push_max_n) == (6.0, None)  # an explicit push is constant
    assert drawn.max_duration_s == STYLED_MAX_DURATION_S
    assert drawn.approach_m > 0.0
    assert drawn_sensor.rate_hz == 200.0
    assert drawn_sensor.force_drift_n == HUMAN.ft_drift_n
    precise, precise_sensor = choose_teacher("precise", {"push_n": 6.0}, {})
    assert precise == TeacherParams(push_n=6.0)
    assert precise_sensor == SensorParams()
    with pytest.raises(InvalidArgumentError, match="teacher parameter speed_m_s"):
        choose_teacher("human", {"speed_m_s": 1.0}, {})
    with pytest.raises(ValidationError, match="push_max_n"):
        TeacherParams(push_n=8.0, push_max_n=5.0)


@pytest.mark.parametrize("command", [["demonstrate", "--out", "unused"], ["robot"]])
def test_an_unknown_teacher_is_one_line_and_exit_2(command):
    args = ["sim", *command, "--scene", "funnel", "--teacher", "robotic"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "invalid --teacher 'robotic'" in lines[0]
    assert "human, precise" in lines[0]


def test_the_robot_teaches_as_a_person_with_events_around_approach_and_retreat(tmp_path):
    styled = StyledTeacher(HUMAN, {"max_duration_s": 60.0})
    written = record_demonstrations("funnel", tmp_path, count=2, seed=5, teacher=styled)
    params = RobotParams(
        teach=2, seed=5, real_time_factor=100.0, teach_wait_s=0.0, exit_after_teach=True
    )
    robot = SimRobot(
        "sim_robot",
        "funnel",
        params=params,
        teacher=styled,
        listen=[f"tcp/127.0.0.1:{free_port()}"],
    )
    robot.open()
    try:
        robot.run()  # returns by itself after the last demonstration
    finally:
        robot.close()
    cell = cell_of("funnel")
    assert len(robot.taught) == 2
    assert robot._sensor.params == robot.sensor_params  # its own sensor again after teaching
    for taught, item in zip(robot.taught, written, strict=True):
        run = item.run
        assert taught.end == run.end
        np.testing.assert_array_equal(taught.start_m, run.start_m)
        np.testing.assert_array_equal(taught.end_m, run.end_m)  # the same physics
        # start to stop event: the whole recording, approach and retreat included
        assert taught.duration_s == pytest.approx(run.duration_s, abs=1e-9)
        gap = gaps_m(cell, read_demonstration(item.path).demonstration.position_m)
        assert gap[0] > 0.005
        assert gap[-1] > 0.005
