"""A quasi-static synthetic teacher: pushes a tool along a scene under Coulomb friction.

The teacher is a person's hand (:mod:`pipeline.synthetic.hand`): it pushes with a force
``F_h`` in a direction that wanders slowly around the desired one (plus a constant bias, the
sum capped at ``max_error_deg``), of a magnitude that is constant or wanders over a range,
with pauses and a tremor, and moves the tool against a viscous damping ``c = |F_h| /
speed_m_s`` (so the tool moves at ``speed_m_s`` in free space). The tool moves
quasi-statically under Coulomb friction (:mod:`pipeline.synthetic.quasistatic`, paper
eq. 1). A demonstration may begin with a free-space **approach** (the tool starts
``approach_m`` back from the start point, against the push, and the hand brings it onto the
surface) and end with a **retreat** (after the goal, a stick or the time limit the hand
pulls the tool back, against its push, for ``retreat_m``), both in the same recording.

The sensor reads ``F_c``, the force of the environment on the tool, plus a constant bias, a
gravity-compensation residual along base ``-z``, a random-walk drift and white noise; the
pose gets white noise. :meth:`Teacher.from_draw` gives the teacher of one demonstration of
a :class:`pipeline.synthetic.person.TeachingStyle`; ``Teacher()`` is the earlier precise
teacher (constant push, no pauses, tremor, approach, retreat or drift).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import numpy.typing as npt

from cprim.pipeline.synthetic.hand import (
    HandSchedule,
    drift_walk_n,
    gravity_residual_vector_n,
    pause_levels,
    push_magnitudes_n,
    slow_sinusoids,
    tremor_force_n,
)
from cprim.pipeline.synthetic.person import TeachingDraw
from cprim.pipeline.synthetic.quasistatic import STICK_STOP_S, integrate
from cprim.pipeline.synthetic.scenes import Scene, as_unit3, as_vec3
from cprim.schemas.arrays import FloatArray, Vec3
from cprim.schemas.demonstration import Demonstration

__all__ = ["RETREAT_TIME_FACTOR", "STICK_STOP_S", "Teacher", "demonstrate"]

#: The retreat may take this many times ``retreat_m / speed_m_s`` (pauses slow it down).
RETREAT_TIME_FACTOR = 4.0


@dataclass(frozen=True)
class Teacher:
    """How a synthetic teacher pushes, and how the robot measures it.

    The defaults are the earlier precise teacher; :meth:`from_draw` gives a person's.

    Attributes
    ----------
    push_n
        Magnitude of the teacher's push, newtons (the low end of the range with
        ``push_max_n``).
    speed_m_s
        Speed reached in free space outside pauses, m/s; the damping is the push's
        magnitude over it.
    deviation_deg
        Peak of the slowly varying deviation of the push from the desired direction, degrees:
        a sum of 3 sinusoids (periods 1-3 s, random phases) along a random direction
        perpendicular to the desired one, scaled so its peak over the demonstration's time
        span is exactly this.
    bias_deg
        Constant deviation, degrees, along another random perpendicular direction.
    force_noise_n
        Standard deviation of white noise on each axis of the force reading, newtons.
    force_bias_n
        Constant bias of the force reading, newtons, base frame.
    position_noise_m
        Standard deviation of white noise on each axis of the position reading, metres.
    rate_hz
        Sample rate of both streams, hertz.
    mu
        Coulomb friction coefficient between the tool and the scene.
    max_error_deg
        Cap of the deviation plus the bias, degrees (the paper's alpha).
    push_max_n
        If set, the push's magnitude wanders over ``[push_n, push_max_n]`` (periods 1-3 s);
        otherwise it is constant.
    pauses_per_s, pause_s
        Pauses (a Poisson process over the pushing time, per second) and the range of
        their lengths, seconds; in a pause the push is 0-20 % of its magnitude.
    tremor_n, tremor_hz
        Amplitude (N) and frequency (Hz) of the hand's tremor along its push.
    approach_m, retreat_m
        Free-space approach before the start point and retreat after the end, metres.
    force_drift_n
        Standard deviation per axis of the force reading's random-walk drift after 10 s, N.
    gravity_residual_n
        Signed gravity-compensation residual of the force reading, along base ``-z``, N.
    """

    push_n: float = 7.0
    speed_m_s: float = 0.03
    deviation_deg: float = 3.0
    bias_deg: float = 0.0
    force_noise_n: float = 0.1
    force_bias_n: Vec3 = (0.0, 0.0, 0.0)
    position_noise_m: float = 5e-5
    rate_hz: float = 100.0
    mu: float = 0.25
    max_error_deg: float = 90.0
    push_max_n: float | None = None
    pauses_per_s: float = 0.0
    pause_s: tuple[float, float] = (0.3, 1.0)
    tremor_n: float = 0.0
    tremor_hz: float = 10.0
    approach_m: float = 0.0
    retreat_m: float = 0.0
    force_drift_n: float = 0.0
    gravity_residual_n: float = 0.0

    def __post_init__(self) -> None:
        positive = {
            "push_n": self.push_n,
            "speed_m_s": self.speed_m_s,
            "rate_hz": self.rate_hz,
            "max_error_deg": self.max_error_deg,
            "tremor_hz": self.tremor_hz,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite, got {value}")
        non_negative = {
            "deviation_deg": self.deviation_deg,
            "bias_deg": self.bias_deg,
            "force_noise_n": self.force_noise_n,
            "position_noise_m": self.position_noise_m,
            "mu": self.mu,
            "pauses_per_s": self.pauses_per_s,
            "tremor_n": self.tremor_n,
            "approach_m": self.approach_m,
            "retreat_m": self.retreat_m,
            "force_drift_n": self.force_drift_n,
        }
        for name, value in non_negative.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative and finite, got {value}")
        if self.deviation_deg + self.bias_deg >= 90.0:
            raise ValueError("deviation_deg + bias_deg must be below 90 degrees")
        if self.max_error_deg > 90.0:
            raise ValueError(f"max_error_deg must be at most 90, got {self.max_error_deg}")
        if self.push_max_n is not None and not (
            math.isfinite(self.push_max_n) and self.push_max_n >= self.push_n
        ):
            raise ValueError(f"push_max_n must be at least push_n, got {self.push_max_n}")
        low_s, high_s = self.pause_s
        if not (math.isfinite(high_s) and 0.0 < low_s <= high_s):
            raise ValueError(f"pause_s must be a range 0 < low <= high, got {self.pause_s}")
        if not math.isfinite(self.gravity_residual_n):
            raise ValueError(f"gravity_residual_n must be finite, got {self.gravity_residual_n}")
        object.__setattr__(self, "force_bias_n", as_vec3(self.force_bias_n, "force_bias_n"))

    @classmethod
    def from_draw(cls, draw: TeachingDraw, **overrides: Any) -> Teacher:
        """The teacher of one demonstration of a :class:`~pipeline.synthetic.person.TeachingStyle`.

        Parameters
        ----------
        draw
            The demonstration's values (:meth:`TeachingStyle.draw`).
        **overrides
            Fields of :class:`Teacher` set instead of the draw's (``mu``, ``rate_hz``, ...).

        Raises
        ------
        ValueError
            If an override is not a field, or a value is out of range.
        """
        values = draw.hand_fields() | draw.sensor_fields()
        known = {field.name for field in fields(cls)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ValueError(f"unknown teacher field(s) {', '.join(unknown)}")
        return cls(**(values | overrides))

    @property
    def damping_n_s_m(self) -> float:
        """Viscous damping of the teacher's hand at the push ``push_n``, N s/m."""
        return self.push_n / self.speed_m_s

    def push_directions(
        self, desired_direction: npt.ArrayLike, t_s: npt.ArrayLike, rng: np.random.Generator
    ) -> FloatArray:
        """Return the unit push direction at each time: the desired one, deviated.

        The desired direction is rotated towards the tangent vector
        ``deviation(t) e_dev + bias e_bias`` by its length (the sphere's exponential map),
        capped at ``max_error_deg``, with ``e_dev`` and ``e_bias`` random unit vectors
        perpendicular to it.

        Parameters
        ----------
        desired_direction
            Shape (3,): the direction the teacher means to push in (normalised here).
        t_s
            Shape (N,): times, seconds, non-empty.
        rng
            Source of the random directions, periods and phases.

        Returns
        -------
        numpy.ndarray
            Shape (N, 3): unit push directions.
        """
        desired = np.array(as_unit3(desired_direction, "desired_direction"))
        times = np.asarray(t_s, dtype=np.float64).reshape(-1)
        first, second = _perpendicular_basis(desired)
        dev_azimuth, bias_azimuth = rng.uniform(0.0, 2.0 * math.pi, size=2)
        wave = slow_sinusoids(times, rng)
        peak = float(np.max(np.abs(wave))) if wave.size else 0.0
        deviation_rad = math.radians(self.deviation_deg) * wave / peak if peak > 0.0 else wave * 0
        e_dev = math.cos(dev_azimuth) * first + math.sin(dev_azimuth) * second
        e_bias = math.cos(bias_azimuth) * first + math.sin(bias_azimuth) * second
        tangent = deviation_rad[:, None] * e_dev + math.radians(self.bias_deg) * e_bias
        angle = np.linalg.norm(tangent, axis=1)
        cap_rad = math.radians(self.max_error_deg)
        over = angle > cap_rad
        if over.any():
            tangent[over] *= (cap_rad / angle[over])[:, None]
            angle[over] = cap_rad
        sinc = np.sinc(angle / math.pi)  # sin(angle) / angle, 1 at 0
        directions: FloatArray = np.cos(angle)[:, None] * desired + sinc[:, None] * tangent
        return directions

    def schedule(
        self, desired_direction: npt.ArrayLike, t_s: npt.ArrayLike, rng: np.random.Generator
    ) -> HandSchedule:
        """The hand's push at each time (:mod:`pipeline.synthetic.hand`).

        Draws from ``rng`` the push directions (:meth:`push_directions`) first, then the
        magnitude's wave, the pauses and the tremor's phase (each only if it is on).

        Parameters
        ----------
        desired_direction
            Shape (3,): the direction the teacher means to push in.
        t_s
            Shape (N,): times from 0, seconds, non-empty.
        rng
            Source of every random draw.
        """
        times = np.asarray(t_s, dtype=np.float64).reshape(-1)
        direction = self.push_directions(desired_direction, times, rng)
        high_n = self.push_n if self.push_max_n is None else self.push_max_n
        return HandSchedule(
            direction=direction,
            magnitude_n=push_magnitudes_n(times, self.push_n, high_n, rng),
            level=pause_levels(times, self.pauses_per_s, self.pause_s, rng),
            tremor_n=tremor_force_n(times, self.tremor_n, self.tremor_hz, rng),
            speed_m_s=self.speed_m_s,
        )

    def retreat_samples(self) -> int:
        """Most samples the retreat may take (0 without one)."""
        if self.retreat_m <= 0.0:
            return 0
        return math.ceil(RETREAT_TIME_FACTOR * self.retreat_m / self.speed_m_s * self.rate_hz)

    def force_offsets_n(self, count: int, rng: np.random.Generator) -> FloatArray:
        """The sensor's bias, gravity residual and drift at ``count`` samples, (count, 3), N."""
        constant = np.array(self.force_bias_n) + gravity_residual_vector_n(self.gravity_residual_n)
        offsets: FloatArray = constant + drift_walk_n(count, self.rate_hz, self.force_drift_n, rng)
        return offsets


def _perpendicular_basis(direction: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors orthogonal to ``direction`` and to each other."""
    helper = np.eye(3)[int(np.argmin(np.abs(direction)))]
    first = np.cross(direction, helper)
    first /= np.linalg.norm(first)
    return first, np.cross(direction, first)


def demonstrate(
    scene: Scene,
    start_m: npt.ArrayLike,
    desired_direction: npt.ArrayLike,
    teacher: Teacher,
    rng: np.random.Generator,
    *,
    max_duration_s: float = 10.0,
    stop_radius_m: float = 0.003,
    source: str = "synthetic",
) -> Demonstration:
    """Simulate one kinesthetic demonstration of pushing towards ``desired_direction``.

    The start point is ``start_m`` projected onto the scene's surface (as is in free space);
    with ``teacher.approach_m`` the tool starts that far back from it, against the first
    push, and the hand brings it there. The tool moves quasi-statically (see
    :mod:`pipeline.synthetic.quasistatic`), sampled at ``teacher.rate_hz`` with a few
    integration sub-steps per sample; after each sub-step a point that went into the
    material is projected back onto the surface, which keeps the tool on a curved wall. The
    push is held over each sample period. The stroke ends at the first sample at the
    scene's goal (cone: closer than ``stop_radius_m`` to the axis; groove: closer than
    ``stop_radius_m`` to the groove line; the phase with two contacts is not simulated),
    after the tool has stuck for 0.5 s while the hand pushes (not in a pause), or at
    ``max_duration_s`` (the approach included); then, with ``teacher.retreat_m``, the hand
    pulls the tool back that far (at most :meth:`Teacher.retreat_samples`) and the
    recording ends.

    Parameters
    ----------
    scene
        The contact geometry.
    start_m
        Shape (3,): start point, base frame, metres.
    desired_direction
        Shape (3,): the direction the teacher means to push in (normalised here).
    teacher
        The teacher's push, damping, friction and the sensors' noise.
    rng
        Source of every random draw: the hand's schedule first (:meth:`Teacher.schedule`),
        then the position noise, then the force noise, then the force drift. The same seed
        gives identical arrays.
    max_duration_s
        Longest approach and stroke, seconds.
    stop_radius_m
        Distance to the goal at which the stroke ends, metres.
    source
        The demonstration's ``source`` label.

    Returns
    -------
    Demonstration
        ``frame_id="base"``; pose and wrench on one clock, integer nanoseconds from 0;
        positions with noise; no orientation or torque; ``force_n`` is the force of the
        environment on the tool plus the sensor's offsets and noise.

    Raises
    ------
    ValueError
        If a parameter is out of range, or the start is already at the goal.
    """
    if not (math.isfinite(max_duration_s) and max_duration_s > 0.0):
        raise ValueError(f"max_duration_s must be positive, got {max_duration_s}")
    if not (math.isfinite(stop_radius_m) and stop_radius_m > 0.0):
        raise ValueError(f"stop_radius_m must be positive, got {stop_radius_m}")
    samples = math.floor(max_duration_s * teacher.rate_hz + 1e-9) + 1
    if samples < 2:
        raise ValueError(f"max_duration_s={max_duration_s} holds fewer than 2 samples")
    start = as_vec3(scene.project_m(start_m), "start_m")
    if scene.at_goal(start, stop_radius_m):
        raise ValueError(f"start {list(start)} is already at the scene's goal")
    t_s = np.arange(samples + teacher.retreat_samples()) / teacher.rate_hz
    schedule = teacher.schedule(desired_direction, t_s, rng)
    if teacher.approach_m > 0.0:
        back = np.array(start) - teacher.approach_m * schedule.direction[0]
        start = (float(back[0]), float(back[1]), float(back[2]))
    position_m, contact_force_n, _ = integrate(
        scene,
        start,
        schedule,
        mu=teacher.mu,
        rate_hz=teacher.rate_hz,
        stroke_samples=samples,
        retreat_m=teacher.retreat_m,
        stop_radius_m=stop_radius_m,
    )
    count = len(position_m)
    position_m = position_m + rng.normal(0.0, teacher.position_noise_m, size=(count, 3))
    force_noise_n = rng.normal(0.0, teacher.force_noise_n, size=(count, 3))
    force_n = contact_force_n + teacher.force_offsets_n(count, rng) + force_noise_n
    t_ns = np.round(np.arange(count) * (1e9 / teacher.rate_hz)).astype(np.int64)
    return Demonstration(
        frame_id="base",
        source=source,
        pose_t_ns=t_ns,
        position_m=position_m,
        wrench_t_ns=t_ns.copy(),
        force_n=force_n,
    )
