"""A quasi-static synthetic teacher: pushes a tool along a scene under Coulomb friction.

The teacher pushes with a force ``F_h`` of constant magnitude in a direction that wanders
slowly around the desired one, and moves the tool against a viscous damping
``c = push_n / speed_m_s`` (so the tool moves at ``speed_m_s`` in free space). On a face
with outward normal ``n`` (paper, Sec. III, eq. 1, without the acceleration term):

- ``F_h . n >= 0``: the tool leaves the face; ``F_c = 0``, ``v = F_h / c``;
- otherwise the normal force is ``N = -F_h . n`` and the tangential drive ``F_t = F_h + N n``;
  if ``|F_t| > mu N`` the tool slides: ``F_c = N n - mu N F_t/|F_t|``,
  ``v = (F_t - mu N F_t/|F_t|) / c``; else it sticks: ``v = 0``, ``F_c = -F_h``.

``F_c`` is the force of the environment on the tool, which is what a gravity-compensated
sensor between the teacher's grasp and the tool measures: while sliding,
``F_c = F_N + |mu F_N| (-v_a)`` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pipeline.synthetic.scenes import ON_SURFACE_M, FloatArray, Scene, Vec3, as_unit3, as_vec3
from schemas.demonstration import Demonstration

#: A demonstration stops when the tool has stuck this long, seconds.
STICK_STOP_S = 0.5
#: Sinusoids summed for the slowly varying deviation of the push direction.
_DEVIATION_TERMS = 3
_DEVIATION_PERIOD_S = (1.0, 3.0)


@dataclass(frozen=True)
class Teacher:
    """How a synthetic teacher pushes, and how the robot measures it.

    Attributes
    ----------
    push_n
        Magnitude of the teacher's push, newtons.
    speed_m_s
        Speed reached in free space, m/s; the damping is ``push_n / speed_m_s``.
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

    def __post_init__(self) -> None:
        positive = {"push_n": self.push_n, "speed_m_s": self.speed_m_s, "rate_hz": self.rate_hz}
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite, got {value}")
        non_negative = {
            "deviation_deg": self.deviation_deg,
            "bias_deg": self.bias_deg,
            "force_noise_n": self.force_noise_n,
            "position_noise_m": self.position_noise_m,
            "mu": self.mu,
        }
        for name, value in non_negative.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative and finite, got {value}")
        if self.deviation_deg + self.bias_deg >= 90.0:
            raise ValueError("deviation_deg + bias_deg must be below 90 degrees")
        object.__setattr__(self, "force_bias_n", as_vec3(self.force_bias_n, "force_bias_n"))

    @property
    def damping_n_s_m(self) -> float:
        """Viscous damping of the teacher's hand, N s/m."""
        return self.push_n / self.speed_m_s

    def push_directions(
        self, desired_direction: npt.ArrayLike, t_s: npt.ArrayLike, rng: np.random.Generator
    ) -> FloatArray:
        """Return the unit push direction at each time: the desired one, deviated.

        The desired direction is rotated towards the tangent vector
        ``deviation(t) e_dev + bias e_bias`` by its length (the sphere's exponential map),
        with ``e_dev`` and ``e_bias`` random unit vectors perpendicular to it.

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
        periods_s = rng.uniform(*_DEVIATION_PERIOD_S, size=_DEVIATION_TERMS)
        phases = rng.uniform(0.0, 2.0 * math.pi, size=_DEVIATION_TERMS)
        weights = rng.uniform(0.5, 1.0, size=_DEVIATION_TERMS)
        wave = np.sin(2.0 * math.pi * times[:, None] / periods_s + phases) @ weights
        peak = float(np.max(np.abs(wave))) if wave.size else 0.0
        deviation_rad = math.radians(self.deviation_deg) * wave / peak if peak > 0.0 else wave * 0
        e_dev = math.cos(dev_azimuth) * first + math.sin(dev_azimuth) * second
        e_bias = math.cos(bias_azimuth) * first + math.sin(bias_azimuth) * second
        tangent = deviation_rad[:, None] * e_dev + math.radians(self.bias_deg) * e_bias
        angle = np.linalg.norm(tangent, axis=1)
        sinc = np.sinc(angle / math.pi)  # sin(angle) / angle, 1 at 0
        directions: FloatArray = np.cos(angle)[:, None] * desired + sinc[:, None] * tangent
        return directions


def _perpendicular_basis(direction: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors orthogonal to ``direction`` and to each other."""
    helper = np.eye(3)[int(np.argmin(np.abs(direction)))]
    first = np.cross(direction, helper)
    first /= np.linalg.norm(first)
    return first, np.cross(direction, first)


def _contact(
    scene: Scene, point: Vec3, push: Vec3, *, mu: float, mobility: float
) -> tuple[Vec3, Vec3, bool]:
    """Velocity (m/s), contact force (N) and whether the tool sticks, at one point."""
    fx, fy, fz = push
    face = scene._face(point)
    if face is None or face[0] > ON_SURFACE_M:
        return (fx * mobility, fy * mobility, fz * mobility), (0.0, 0.0, 0.0), False
    _, nx, ny, nz = face
    pressing = fx * nx + fy * ny + fz * nz
    if pressing >= 0.0:
        return (fx * mobility, fy * mobility, fz * mobility), (0.0, 0.0, 0.0), False
    normal_n = -pressing
    tx, ty, tz = fx + normal_n * nx, fy + normal_n * ny, fz + normal_n * nz
    drive_n = math.sqrt(tx * tx + ty * ty + tz * tz)
    if drive_n > mu * normal_n:
        keep = 1.0 - mu * normal_n / drive_n  # the share of the drive friction leaves
        velocity = (tx * keep * mobility, ty * keep * mobility, tz * keep * mobility)
        force = (tx * keep - fx, ty * keep - fy, tz * keep - fz)  # N n - mu N F_t/|F_t|
        return velocity, force, False
    return (0.0, 0.0, 0.0), (-fx, -fy, -fz), True


def _settle(scene: Scene, point: Vec3) -> Vec3:
    """Project a point that went inside the material back onto the surface."""
    face = scene._face(point)
    if face is not None and face[0] < 0.0:
        return scene._project(point)
    return point


def _integrate(
    scene: Scene,
    start: Vec3,
    push_n: FloatArray,
    teacher: Teacher,
    stop_radius_m: float,
) -> tuple[FloatArray, FloatArray]:
    """Return true positions (K, 3) and contact forces (K, 3), K <= len(push_n)."""
    dt_s = 1.0 / teacher.rate_hz
    travel_m = teacher.speed_m_s * dt_s
    substeps = max(scene.min_substeps, math.ceil(4.0 * travel_m / stop_radius_m))
    h_s = dt_s / substeps
    mobility = 1.0 / teacher.damping_n_s_m
    stick_samples = math.ceil(STICK_STOP_S * teacher.rate_hz - 1e-9)
    pushes: list[Vec3] = [(p[0], p[1], p[2]) for p in push_n.tolist()]
    positions: list[Vec3] = []
    forces: list[Vec3] = []
    point = start
    stuck_for = 0
    for k, push in enumerate(pushes):
        velocity, force, stuck = _contact(scene, point, push, mu=teacher.mu, mobility=mobility)
        positions.append(point)
        forces.append(force)
        stuck_for = stuck_for + 1 if stuck else 0
        if k > 0 and scene._at_goal(point, stop_radius_m):
            break
        if stuck_for > stick_samples or k == len(pushes) - 1:
            break
        for step in range(substeps):
            if step:
                velocity = _contact(scene, point, push, mu=teacher.mu, mobility=mobility)[0]
            x, y, z = point
            point = _settle(
                scene, (x + velocity[0] * h_s, y + velocity[1] * h_s, z + velocity[2] * h_s)
            )
            if scene._at_goal(point, stop_radius_m):
                break  # stay here: the two-contact phase at the goal is not simulated
    return np.array(positions), np.array(forces)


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

    The tool starts at ``start_m`` projected onto the scene's surface (as is in free space)
    and moves quasi-statically (see the module docstring), sampled at ``teacher.rate_hz``
    with a few integration sub-steps per sample; after each sub-step a point that went into
    the material is projected back onto the surface, which keeps the tool on a curved wall.
    The push is held over each sample interval. The demonstration stops at the first sample
    at the scene's goal (cone: closer than ``stop_radius_m`` to the axis; groove: closer than
    ``stop_radius_m`` to the groove line; the phase with two contacts is not simulated),
    after the tool has stuck for 0.5 s, or at ``max_duration_s``.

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
        Source of every random draw: the push deviation first, then the position noise,
        then the force noise. The same seed gives identical arrays.
    max_duration_s
        Longest demonstration, seconds.
    stop_radius_m
        Distance to the goal at which the demonstration ends, metres.
    source
        The demonstration's ``source`` label.

    Returns
    -------
    Demonstration
        ``frame_id="base"``; pose and wrench on one clock, integer nanoseconds from 0;
        positions with noise; no orientation or torque; ``force_n`` is the force of the
        environment on the tool plus the sensor's bias and noise.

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
    t_s = np.arange(samples) / teacher.rate_hz
    push_n = teacher.push_n * teacher.push_directions(desired_direction, t_s, rng)
    position_m, contact_force_n = _integrate(scene, start, push_n, teacher, stop_radius_m)
    count = len(position_m)
    position_m = position_m + rng.normal(0.0, teacher.position_noise_m, size=(count, 3))
    force_n = (
        contact_force_n
        + np.array(teacher.force_bias_n)
        + rng.normal(0.0, teacher.force_noise_n, size=(count, 3))
    )
    t_ns = np.round(np.arange(count) * (1e9 / teacher.rate_hz)).astype(np.int64)
    return Demonstration(
        frame_id="base",
        source=source,
        pose_t_ns=t_ns,
        position_m=position_m,
        wrench_t_ns=t_ns.copy(),
        force_n=force_n,
    )
