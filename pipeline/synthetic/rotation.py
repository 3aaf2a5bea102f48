"""Synthetic 6-D demonstrations: a tool turning against a rotational constraint while it moves.

No physics engine: the quasi-static teacher of :mod:`pipeline.synthetic.quasistatic`, for
orientations. About the reference point ``p`` (the centre of compliance, fixed in the tool
frame) the hand applies a torque ``tau_h`` and the tool turns at ``omega = m tau`` (an
angular mobility ``m``, rad/s per N m) under the total torque. A contact force ``f`` at a
point ``c`` of the tool (tool frame, relative to ``p``) adds ``(R c) x f``. A
:class:`RotationalFace` (normal ``n`` in rotation space) is the rotational analogue of a
surface under Coulomb friction: if the drive ``tau_d`` turns into it (``tau_d . n < 0``),
its normal torque is ``N = -tau_d . n`` and the tool slides along the face with friction
``mu N``, or sticks. The reference point itself moves at a given velocity.

What is recorded is what a wrist sensor and a tracker give: the tool origin
``r_s = r_p - R p`` and the torque about it, ``tau_s = tau_p + (R p) x f``, with white noise
on every stream; the learner must refer them back to ``p``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from cprim.schemas.arrays import FloatArray, Vec3
from cprim.schemas.demonstration import Demonstration

#: A tool tip 0.1 m below the tool origin (the sensor side): the reference point of the sets.
TIP_M = (0.0, 0.0, -0.1)


@dataclass(frozen=True)
class RotationalFace:
    """A rotational constraint: it resists turning along ``-normal``, with friction ``mu``."""

    normal: Vec3
    mu: float = 0.2


@dataclass(frozen=True)
class Motion6D:
    """One demonstration's teacher and contact, constant over its duration (base frame).

    Attributes
    ----------
    hand_torque_nm
        The teacher's torque about the reference point.
    velocity_m_s
        The reference point's velocity.
    contact_force_n
        The contact force on the tool.
    contact_point_m
        Where it acts, tool frame, relative to the reference point.
    face
        A rotational constraint, or none.
    duration_s, mobility_rad_s_nm
        Length; angular mobility.
    """

    hand_torque_nm: Vec3
    velocity_m_s: Vec3 = (0.0, 0.0, 0.0)
    contact_force_n: Vec3 = (0.0, 0.0, 0.0)
    contact_point_m: Vec3 = (0.0, 0.0, 0.0)
    face: RotationalFace | None = None
    duration_s: float = 3.0
    mobility_rad_s_nm: float = 1.0


def _turn(motion: Motion6D, rotation: Rotation) -> tuple[FloatArray, FloatArray]:
    """Angular velocity (rad/s) and contact torque about the reference point (N m)."""
    force = np.asarray(motion.contact_force_n, dtype=np.float64)
    lever = np.cross(rotation.apply(np.asarray(motion.contact_point_m, dtype=np.float64)), force)
    drive = np.asarray(motion.hand_torque_nm, dtype=np.float64) + lever
    face = motion.face
    if face is None or float(drive @ np.asarray(face.normal)) >= 0.0:
        return motion.mobility_rad_s_nm * drive, lever
    normal = np.asarray(face.normal, dtype=np.float64)
    pressing = -float(drive @ normal)
    tangent = drive + pressing * normal
    size = float(np.linalg.norm(tangent))
    if size <= face.mu * pressing:
        return np.zeros(3), lever - drive  # stuck: the face holds the drive
    friction = face.mu * pressing * tangent / size
    omega = motion.mobility_rad_s_nm * (tangent - friction)
    return omega, lever + pressing * normal - friction


def demonstrate_6d(
    motion: Motion6D,
    *,
    reference_point_m: Sequence[float] = TIP_M,
    start_xyzw: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    rate_hz: float = 100.0,
    position_noise_m: float = 5e-5,
    angle_noise_rad: float = 5e-4,
    force_noise_n: float = 0.1,
    torque_noise_nm: float = 0.003,
    seed: int = 0,
    source: str = "synthetic-6d",
) -> Demonstration:
    """Record one 6-D demonstration (tool origin and torque about it, with noise)."""
    count = round(motion.duration_s * rate_hz) + 1
    dt = 1.0 / rate_hz
    point = np.asarray(reference_point_m, dtype=np.float64)
    velocity = np.asarray(motion.velocity_m_s, dtype=np.float64)
    force = np.asarray(motion.contact_force_n, dtype=np.float64)
    rotation = Rotation.from_quat(np.asarray(start_xyzw, dtype=np.float64))
    reference = np.zeros(3)
    quats, origins, torques = [], [], []
    for _ in range(count):
        omega, torque = _turn(motion, rotation)
        arm = rotation.apply(point)
        quats.append(rotation.as_quat())
        origins.append(reference - arm)
        torques.append(torque + np.cross(arm, force))
        rotation = Rotation.from_rotvec(omega * dt) * rotation
        reference = reference + velocity * dt
    rng = np.random.default_rng(seed)
    jitter = Rotation.from_rotvec(rng.normal(0.0, angle_noise_rad, (count, 3)))
    orientation = (jitter * Rotation.from_quat(np.array(quats))).as_quat()
    t_ns = np.round(np.arange(count) * 1e9 / rate_hz).astype(np.int64)
    return Demonstration(
        source=source,
        pose_t_ns=t_ns,
        position_m=np.array(origins) + rng.normal(0.0, position_noise_m, (count, 3)),
        orientation_xyzw=orientation,
        wrench_t_ns=t_ns,
        force_n=force + rng.normal(0.0, force_noise_n, (count, 3)),
        torque_nm=np.array(torques) + rng.normal(0.0, torque_noise_nm, (count, 3)),
    )


def _perpendicular(axis: FloatArray, angle_rad: float) -> FloatArray:
    """A unit vector perpendicular to ``axis``, at ``angle_rad`` about it from a fixed one."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    return np.asarray(np.cos(angle_rad) * u + np.sin(angle_rad) * w, dtype=np.float64)


def _tilted(axis: FloatArray, error_deg: float, rng: np.random.Generator) -> FloatArray:
    """``axis`` turned by ``error_deg`` toward a random perpendicular (the teacher's error)."""
    across = _perpendicular(axis, float(rng.uniform(0.0, 2.0 * np.pi)))
    angle = np.radians(error_deg)
    return np.asarray(np.cos(angle) * axis + np.sin(angle) * across, dtype=np.float64)


def rotational_funnel(
    axis: Sequence[float],
    sides_deg: Sequence[float] = (0.0, 90.0),
    *,
    face_deg: float = 60.0,
    velocity_m_s: Sequence[float] = (0.01, 0.0, 0.0),
    torque_nm: float = 0.3,
    error_deg: float = 3.0,
    seed: int = 0,
) -> list[Demonstration]:
    """One demonstration per side: turning about ``axis`` against a face tilted into it.

    Each side's face has normal ``sin(face) u - cos(face) axis`` (``u`` perpendicular to
    the axis, at the side's angle about it): it resists the desired turn and deflects it
    sideways by ``90 - face_deg`` degrees, as a funnel's wall deflects a translation. The
    reference point translates at ``velocity_m_s`` at the same time (free space: no force).
    Ground truth: the angular direction ``axis``; one rotational compliant axis per
    distinct side line (as the translational funnel). An empty ``sides_deg`` is not
    allowed; ``face_deg`` = 90 is a free turn.
    """
    unit = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    rng = np.random.default_rng(seed)
    demos = []
    for index, side in enumerate(sides_deg):
        u = _perpendicular(unit, np.radians(side))
        normal = np.sin(np.radians(face_deg)) * u - np.cos(np.radians(face_deg)) * unit
        face = None if face_deg >= 90.0 else RotationalFace(normal=tuple(normal.tolist()))
        hand = torque_nm * _tilted(unit, error_deg, rng)
        motion = Motion6D(
            hand_torque_nm=tuple(hand.tolist()),
            velocity_m_s=(velocity_m_s[0], velocity_m_s[1], velocity_m_s[2]),
            face=face,
        )
        demos.append(demonstrate_6d(motion, seed=seed * 100 + index, source=f"turn-{side:g}deg"))
    return demos


def contact_tilt(
    count: int = 2,
    *,
    force_n: float = 5.0,
    lever_m: float = 0.02,
    seed: int = 0,
) -> list[Demonstration]:
    """A peg pushed down whose chamfer contact tilts it: the turn is the contact's.

    The reference point (the tip) moves down at 1 cm/s; the contact force ``(0, 0,
    force_n)`` acts at ``lever_m`` beside the tip along the tool's x axis, so its torque
    about the tip, ``(R c) x f``, tilts the tool about -y; the hand applies no torque.
    Ground truth: no angular direction, one rotational compliant axis along -y.
    """
    demos = []
    for index in range(count):
        motion = Motion6D(
            hand_torque_nm=(0.0, 0.0, 0.0),
            velocity_m_s=(0.0, 0.0, -0.01),
            contact_force_n=(0.0, 0.0, force_n),
            contact_point_m=(lever_m, 0.0, 0.0),
            mobility_rad_s_nm=2.0,
        )
        demos.append(demonstrate_6d(motion, seed=seed * 100 + index, source=f"tilt-{index}"))
    return demos


def sliding_turn(
    count: int = 2, *, normal_n: float = 5.0, mu: float = 0.3, seed: int = 0
) -> list[Demonstration]:
    """The tip slides along +x on a floor while the hand turns the tool about z.

    The floor's force ``(-mu N, 0, N)`` acts at the tip (the reference point :data:`TIP_M`),
    so about the tip it makes no torque; about the tool origin, 0.1 m above, it makes
    ``(0, 0.1 mu N, 0)``. Ground truth about the tip: the translation +x, the angular
    direction +z, no compliant axis in rotation.
    """
    demos = []
    for index in range(count):
        motion = Motion6D(
            hand_torque_nm=(0.0, 0.0, 0.3),
            velocity_m_s=(0.01, 0.0, 0.0),
            contact_force_n=(-mu * normal_n, 0.0, normal_n),
        )
        demos.append(demonstrate_6d(motion, seed=seed * 100 + index, source=f"slide-{index}"))
    return demos


def held(count: int = 2, *, seed: int = 0) -> list[Demonstration]:
    """The tip moves along +x in free space; the hand holds the orientation (no turn)."""
    motion = Motion6D(hand_torque_nm=(0.0, 0.0, 0.0), velocity_m_s=(0.01, 0.0, 0.0))
    return [
        demonstrate_6d(motion, seed=seed * 100 + index, source=f"held-{index}")
        for index in range(count)
    ]
