"""The analytic teacher's physics: a quasi-static tool pushed through a scene under Coulomb.

The hand pushes with ``F_h`` against a viscous damping ``c`` (the tool moves at ``F_h / c``
in free space). On a face with outward normal ``n`` (paper, Sec. III, eq. 1, without the
acceleration term):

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

from cprim.pipeline.synthetic.hand import HandSchedule
from cprim.pipeline.synthetic.scenes import ON_SURFACE_M, Scene
from cprim.schemas.arrays import FloatArray, Vec3

#: A demonstration stops when the tool has stuck this long (while the hand pushes), seconds.
STICK_STOP_S = 0.5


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


@dataclass(frozen=True)
class _Stepper:
    """Moves the tool over one sample period in sub-steps (module docstring)."""

    scene: Scene
    mu: float
    substeps: int
    h_s: float

    def advance(
        self, point: Vec3, push: Vec3, mobility: float, velocity: Vec3, goal_radius_m: float
    ) -> Vec3:
        """The point after one period; stops at the goal if ``goal_radius_m`` > 0."""
        scene, h_s = self.scene, self.h_s
        for step in range(self.substeps):
            if step:
                velocity = _contact(scene, point, push, mu=self.mu, mobility=mobility)[0]
            x, y, z = point
            point = _settle(
                scene, (x + velocity[0] * h_s, y + velocity[1] * h_s, z + velocity[2] * h_s)
            )
            if goal_radius_m > 0.0 and scene._at_goal(point, goal_radius_m):
                break  # stay here: the two-contact phase at the goal is not simulated
        return point


def integrate(
    scene: Scene,
    start: Vec3,
    schedule: HandSchedule,
    *,
    mu: float,
    rate_hz: float,
    stroke_samples: int,
    retreat_m: float,
    stop_radius_m: float,
) -> tuple[FloatArray, FloatArray, int]:
    """Push the tool from ``start`` as ``schedule`` says: the stroke, then the retreat.

    The stroke runs from the first sample until the goal (a sample closer than
    ``stop_radius_m``), a stick of :data:`STICK_STOP_S` outside pauses, or
    ``stroke_samples``; then, if ``retreat_m`` > 0, the hand pushes the other way
    (``schedule.forces_n(-1)``) until the tool is ``retreat_m`` from where the stroke
    ended, or the schedule runs out.

    Parameters
    ----------
    scene
        The contact geometry.
    start
        The tool's first position, metres.
    schedule
        The hand's push and damping at each sample; at least ``stroke_samples`` long.
    mu
        Coulomb friction coefficient.
    rate_hz
        Sample rate, hertz.
    stroke_samples
        Most samples of the stroke (the approach included).
    retreat_m
        Length of the retreat, metres (0: none).
    stop_radius_m
        Distance to the goal that ends the stroke, metres.

    Returns
    -------
    tuple
        True positions (K, 3), contact forces (K, 3), and the index of the sample where the
        stroke ended.
    """
    dt_s = 1.0 / rate_hz
    travel_m = schedule.speed_m_s * dt_s
    substeps = max(scene.min_substeps, math.ceil(4.0 * travel_m / stop_radius_m))
    stepper = _Stepper(scene, mu, substeps, dt_s / substeps)
    stick_samples = math.ceil(STICK_STOP_S * rate_hz - 1e-9)
    pushes: list[Vec3] = [(p[0], p[1], p[2]) for p in schedule.forces_n().tolist()]
    mobilities: list[float] = (1.0 / schedule.damping_n_s_m).tolist()
    paused: list[bool] = schedule.paused.tolist()
    positions: list[Vec3] = []
    forces: list[Vec3] = []
    point = start
    stuck_for = 0
    for k in range(stroke_samples):
        push, mobility = pushes[k], mobilities[k]
        velocity, force, stuck = _contact(scene, point, push, mu=mu, mobility=mobility)
        positions.append(point)
        forces.append(force)
        stuck_for = stuck_for + 1 if stuck and not paused[k] else 0
        if k > 0 and scene._at_goal(point, stop_radius_m):
            break
        if stuck_for > stick_samples or k == stroke_samples - 1:
            break
        point = stepper.advance(point, push, mobility, velocity, stop_radius_m)
    end = len(positions) - 1
    if retreat_m > 0.0:
        lifts: list[Vec3] = [(p[0], p[1], p[2]) for p in schedule.forces_n(-1.0).tolist()]
        end_point = point
        for k in range(end, len(lifts) - 1):
            velocity = _contact(scene, point, lifts[k], mu=mu, mobility=mobilities[k])[0]
            point = stepper.advance(point, lifts[k], mobilities[k], velocity, 0.0)
            force = _contact(scene, point, lifts[k + 1], mu=mu, mobility=mobilities[k + 1])[1]
            positions.append(point)
            forces.append(force)
            if math.dist(point, end_point) >= retreat_m:
                break
    return np.array(positions), np.array(forces), end
