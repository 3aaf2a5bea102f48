"""The simulated teacher: pushes the tool along a scene, as a person demonstrating would.

The teacher holds the tool and applies, on the three slide joints, the force
``F = push(t) - c(t) v``: ``push(t)`` points in a direction that wanders slowly around the
desired one (a sum of sinusoids with periods of 1-3 s and a peak of ``deviation_deg``, plus
a constant per-demonstration ``bias_deg``, the sum capped at ``max_error_deg``), held over
each sample period; ``c = |push| / speed_m_s`` is the damping of the hand, which keeps the
speed at a few cm/s (docs/architecture.md#the-simulated-cell: above about 0.1 m/s the soft
contact lifts off). The push and
its series are the analytic teacher's (:meth:`pipeline.synthetic.Teacher.schedule`,
:mod:`pipeline.synthetic.hand`): with a person's parameters (``TeacherParams.from_draw``,
``cprim sim demonstrate --teacher human``) its magnitude also wanders over
``[push_n, push_max_n]``, it pauses (0-20 % of the push, the tool nearly at rest and still
in contact) and trembles (``tremor_n`` at ``tremor_hz`` along the push).

A demonstration has up to three phases in one recording: the **approach** (the tool starts
at rest ``approach_m`` back from the start, against the first push, and the hand brings it
through free space onto the surface), the **stroke**, which ends at the scene's goal (the
tool centre within ``goal_radius_m`` of it), when the tool has been slower than
``stall_speed_m_s`` for ``stall_time_s`` while the hand pushes (pauses do not count), or at
the time limit (approach included), and the **retreat** (the hand pushes the other way,
roughly against the desired direction, until the tool is ``retreat_m`` from where the
stroke ended). The precise defaults have no approach and no retreat: the tool starts at
rest, touching the scene. The simulated sensor (:mod:`services.sim.sensor`) records it.
:class:`Lesson` is that push model and those end rules one sample period at a time:
:func:`demonstrate` runs it in a tight loop, the simulated robot in real time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import numpy.typing as npt

from cprim.pipeline.synthetic import Teacher
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.services.errors import InvalidArgumentError, InvalidStartError
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import SensorParams, TeacherParams
from cprim.services.sim.sensor import FtSensor, mean_force_n, steps_per_sample

#: The hand's damping ``c`` is applied as an explicit force while ``c dt / m`` is at most
#: this (accurate to a few percent per step), as MuJoCo joint damping (implicit) above.
EXPLICIT_DAMPING_LIMIT = 0.5


class DemonstrationEnd(StrEnum):
    """Why a simulated demonstration ended."""

    GOAL = "goal"
    STALL = "stall"
    TIME = "time"


@dataclass(frozen=True)
class DemonstrationRun:
    """One simulated demonstration and what happened in it.

    Attributes
    ----------
    demonstration
        What the sensor recorded (with noise), base frame.
    start_m, end_m
        Shape (3,): true tool centre at the start of the stroke (on the surface, after the
        approach if any) and where the stroke ended (before the retreat), metres.
    end
        Why it ended.
    distance_to_goal_m
        Distance of ``end_m`` to the scene's goal (``nan`` without one), metres.
    travel_m
        Net displacement of the stroke ``|end_m - start_m|``, metres.
    mean_force_n
        Mean magnitude of the recorded force, newtons.
    duration_s
        Time from the first to the last sample (approach and retreat included), seconds.
    """

    demonstration: Demonstration
    start_m: FloatArray
    end_m: FloatArray
    end: DemonstrationEnd
    distance_to_goal_m: float
    travel_m: float
    mean_force_n: float
    duration_s: float


def _unit(direction: npt.ArrayLike) -> FloatArray:
    vector = np.asarray(direction, dtype=np.float64).reshape(-1)
    norm = float(np.linalg.norm(vector)) if vector.shape == (3,) else 0.0
    if not (math.isfinite(norm) and norm > 1e-9):
        raise InvalidArgumentError(
            f"invalid teacher direction {vector.tolist()}: needs 3 finite numbers, not all 0"
        )
    unit: FloatArray = vector / norm
    return unit


class Lesson:
    """One demonstration as the teacher gives it, one sample period at a time.

    The teacher's push model and end rules, shared by :func:`demonstrate` (a tight loop)
    and the simulated robot (:mod:`services.sim.robot`, paced in real time). Building a
    lesson checks the start and draws the whole push schedule from ``rng``; the caller puts
    the tool at rest at :attr:`reset_m` (:meth:`Cell.reset`), then alternates
    :meth:`run_period` and :meth:`end_after_period` until the latter says why it ended
    (after the retreat, if any).

    Parameters
    ----------
    cell
        The cell (its scene gives the goal, the push direction and the time limit).
    start_m
        Shape (3,): the tool centre at the start, touching the scene (metres, base frame).
    rng
        Source of the push's schedule (drawn here, before anything else).
    teacher
        How the teacher pushes and when it stops.
    rate_hz
        The sensor rate: the push is held over each sample period of ``1 / rate_hz``.
    direction
        Shape (3,): the desired direction of the push; the scene's if ``None``.

    Attributes
    ----------
    start_m
        Shape (3,): the checked start, metres.
    reset_m
        Shape (3,): where the tool starts at rest: ``start_m``, or ``approach_m`` back from
        it against the first push, metres.
    steps_per_sample
        Physics steps in one sample period.
    periods
        Sample periods until the time limit of the approach and the stroke.
    samples
        Most samples of the whole recording (the retreat included).
    end_m
        Shape (3,): the tool centre where the stroke ended (``None`` before), metres.
    schedule
        The hand's push at each sample (:class:`pipeline.synthetic.hand.HandSchedule`).

    Raises
    ------
    StartOffSurfaceError
        If the start does not touch the scene's surfaces.
    InvalidStartError
        If the start is already within ``goal_radius_m`` of the goal.
    InvalidArgumentError
        If the direction is zero or the sensor rate does not fit the time step.
    """

    def __init__(
        self,
        cell: Cell,
        start_m: npt.ArrayLike,
        rng: np.random.Generator,
        *,
        teacher: TeacherParams,
        rate_hz: float,
        direction: npt.ArrayLike | None = None,
    ) -> None:
        scene = cell.scene
        self.cell = cell
        self.start_m = scene.check_tool_centre(start_m)
        desired = _unit(scene.push_direction if direction is None else direction)
        start_distance = scene.goal.distance_m(self.start_m)
        if start_distance < teacher.goal_radius_m:
            raise InvalidStartError(
                f"start {np.round(self.start_m, 5).tolist()} is already at the goal of scene "
                f"{scene.name!r} ({1e3 * start_distance:.2f} mm < goal_radius_m "
                f"{1e3 * teacher.goal_radius_m:g} mm)"
            )
        self.steps_per_sample = steps_per_sample(rate_hz, cell.timestep_s)
        duration_s = teacher.max_duration_s or scene.duration_s
        stroke_samples = math.floor(duration_s * rate_hz + 1e-9) + 1
        self.periods = stroke_samples - 1
        hand = _hand(teacher, rate_hz)
        self.samples = stroke_samples + hand.retreat_samples()
        times_s = np.arange(self.samples) / rate_hz
        self.schedule = hand.schedule(desired, times_s, rng)
        self.reset_m: FloatArray = self.start_m - teacher.approach_m * self.schedule.direction[0]
        self._pushes: list[list[float]] = self.schedule.forces_n().tolist()
        self._lifts: list[list[float]] = self.schedule.forces_n(-1.0).tolist()
        self._dampings: list[float] = self.schedule.damping_n_s_m.tolist()
        self._paused: list[bool] = self.schedule.paused.tolist()
        self._retreat_m = teacher.retreat_m
        self._step_per_mass = cell.timestep_s / cell.mass_kg
        self._goal_radius_m = teacher.goal_radius_m
        self._stall_speed2 = teacher.stall_speed_m_s**2
        self._stall_samples = math.ceil(teacher.stall_time_s * rate_hz - 1e-9)
        self._slow_for = 0
        self._end: DemonstrationEnd | None = None
        self.end_m: FloatArray | None = None
        self.periods_done = 0

    def run_period(self, accumulate: Callable[[], None]) -> None:
        """Push for one sample period: ``F = push - c v`` at every step, then ``accumulate()``.

        The damping is the hand's force ``- c v`` from the last step's velocity (explicit)
        while ``c dt / m`` is at most :data:`EXPLICIT_DAMPING_LIMIT`, as it always is for
        the precise teacher; a stiffer hand (a person pushing 12 N at 1 cm/s: ``c dt / m``
        up to 2.4, where the explicit force diverges) is the joints' damping for the
        period, which MuJoCo's Euler integrator applies implicitly.
        """
        cell = self.cell
        velocity, command, step = cell.velocity_m_s, cell.force_command_n, cell.step
        index = self.periods_done
        px, py, pz = (self._pushes if self._end is None else self._lifts)[index]
        damping = self._dampings[index]
        if damping * self._step_per_mass > EXPLICIT_DAMPING_LIMIT:
            joints = cell.model.dof_damping
            command[:] = (px, py, pz)
            joints[:] = damping
            try:
                for _ in range(self.steps_per_sample):
                    step()
                    accumulate()
            finally:
                joints[:] = 0.0
        else:
            for _ in range(self.steps_per_sample):
                vx, vy, vz = velocity.tolist()
                command[:] = (px - damping * vx, py - damping * vy, pz - damping * vz)
                step()
                accumulate()
        self.periods_done += 1

    def end_after_period(self) -> DemonstrationEnd | None:
        """Why the demonstration ends after the last period (goal, stall, time), or ``None``.

        When the stroke ends the retreat begins (if any): the reason comes once it is over.
        """
        if self._end is not None:
            return self._end if self._retreated() else None
        end = self._stroke_end()
        if end is None:
            return None
        self._end = end
        self.end_m = self.cell.position_m.copy()
        if self._retreat_m > 0.0 and self.periods_done < self.samples - 1:
            return None
        return end

    def _stroke_end(self) -> DemonstrationEnd | None:
        cell = self.cell
        if cell.scene.goal.distance_m(cell.position_m) < self._goal_radius_m:
            return DemonstrationEnd.GOAL
        vx, vy, vz = cell.velocity_m_s.tolist()
        slow = vx * vx + vy * vy + vz * vz < self._stall_speed2
        pushing = not self._paused[self.periods_done - 1]
        self._slow_for = self._slow_for + 1 if slow and pushing else 0
        if self._slow_for >= self._stall_samples:
            return DemonstrationEnd.STALL
        if self.periods_done >= self.periods:
            return DemonstrationEnd.TIME
        return None

    def _retreated(self) -> bool:
        assert self.end_m is not None
        away_m = float(np.linalg.norm(self.cell.position_m - self.end_m))
        return away_m >= self._retreat_m or self.periods_done >= self.samples - 1


def _hand(teacher: TeacherParams, rate_hz: float) -> Teacher:
    """The analytic teacher with the same hand, for its schedule."""
    return Teacher(
        push_n=teacher.push_n,
        speed_m_s=teacher.speed_m_s,
        deviation_deg=teacher.deviation_deg,
        bias_deg=teacher.bias_deg,
        rate_hz=rate_hz,
        max_error_deg=teacher.max_error_deg,
        push_max_n=teacher.push_max_n,
        pauses_per_s=teacher.pauses_per_s,
        pause_s=teacher.pause_s,
        tremor_n=teacher.tremor_n,
        tremor_hz=teacher.tremor_hz,
        retreat_m=teacher.retreat_m,
    )


def demonstrate(
    cell: Cell,
    start_m: npt.ArrayLike,
    rng: np.random.Generator,
    *,
    teacher: TeacherParams | None = None,
    sensor: SensorParams | None = None,
    direction: npt.ArrayLike | None = None,
    source: str = "sim",
) -> DemonstrationRun:
    """Give one demonstration in the cell's scene from a tool centre ``start_m``.

    Parameters
    ----------
    cell
        The cell (its scene gives the goal, the push direction and the time limit).
    start_m
        Shape (3,): the tool centre at the start, touching the scene; see
        :meth:`services.sim.scene.Scene.tool_centre_m`.
    rng
        Source of every random draw: the push's schedule first, then the position noise,
        then the force noise, then the force drift. The same seed gives identical arrays.
    teacher, sensor
        How the teacher pushes and how the sensor measures (defaults if ``None``).
    direction
        Shape (3,): the desired direction of the push; the scene's if ``None``.
    source
        The demonstration's ``source`` label.

    Raises
    ------
    StartOffSurfaceError
        If the start does not touch the scene's surfaces.
    InvalidStartError
        If the start is already within ``goal_radius_m`` of the goal.
    InvalidArgumentError
        If the direction is zero or the sensor rate does not fit the time step.
    SimulationError
        If the physics diverged.
    """
    teacher = teacher or TeacherParams()
    sensor_params = sensor or SensorParams()
    scene = cell.scene
    lesson = Lesson(
        cell, start_m, rng, teacher=teacher, rate_hz=sensor_params.rate_hz, direction=direction
    )
    log = FtSensor(cell, sensor_params, lesson.samples)
    cell.reset(lesson.reset_m)
    log.take_sample()
    end = DemonstrationEnd.TIME if lesson.periods == 0 else None
    while end is None:
        lesson.run_period(log.accumulate)
        log.take_sample()
        end = lesson.end_after_period()
    cell.check()
    demo = log.demonstration(rng, source=source, frame_id=cell.params.frame_id)
    end_m = log.position_m[-1].copy() if lesson.end_m is None else lesson.end_m
    return DemonstrationRun(
        demonstration=demo,
        start_m=lesson.start_m.copy(),
        end_m=end_m,
        end=end,
        distance_to_goal_m=scene.goal.distance_m(end_m),
        travel_m=float(np.linalg.norm(end_m - lesson.start_m)),
        mean_force_n=mean_force_n(demo.force_n),
        duration_s=float(demo.duration_s),
    )
