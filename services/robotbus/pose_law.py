"""The pose error and wrench of a 6-D impedance command (``ImpedanceCommandV2``).

The law both ends of the bus use (docs/contracts.md#the-robot-side-of-the-bus): the executor
to plan its set-point (:mod:`services.executor.control6d`), a robot's controller to apply
the latest command. With the set-point pose ``(x*, q*)`` and the current pose ``(x, q)`` of
the reference point, both in the base frame,

    e = (x* - x, log(q* q^-1)),   w = K e - D (v, omega)

where ``w = (F, tau)`` is the wrench at the reference point (the force, and the torque
about the point), ``(v, omega)`` its twist, and ``K``, ``D`` 6x6. ``log(q* q^-1)`` is the
rotation vector (axis times angle, base frame) that turns the current orientation onto the
set-point's along the shortest path: ``q`` and ``-q`` are the same orientation and give the
same error, and its angle is at most pi. Never Euler angles.

Quaternions are ``(x, y, z, w)`` numpy arrays of shape (4,), unit; rotation vectors are
shape (3,), radians. Pure numpy, no state.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray

#: Below this sine of half the angle, log and exp use their series (no division by ~0).
_SMALL = 1e-9
#: A quaternion further than this from unit norm is refused (not re-normalised silently).
QUATERNION_NORM_TOLERANCE = 1e-3


def unit_quaternion(values: npt.ArrayLike, name: str = "quaternion") -> FloatArray:
    """``values`` as a unit quaternion ``(x, y, z, w)``, re-normalised.

    Raises
    ------
    ValueError
        Naming ``name``: not 4 finite values, or a norm off 1 by more than
        :data:`QUATERNION_NORM_TOLERANCE`.
    """
    q = np.asarray(values, dtype=np.float64).reshape(-1)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(f"{name}: expected 4 finite values (x, y, z, w), got {q.tolist()}")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise ValueError(f"{name}: norm {norm:.6g} is not 1 (a unit quaternion x, y, z, w)")
    unit: FloatArray = q / norm
    return unit


def multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    """The Hamilton product ``a b`` (rotate by ``b``, then by ``a``), ``(x, y, z, w)``."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def conjugate(q: FloatArray) -> FloatArray:
    """``q^-1`` of a unit quaternion."""
    return np.array([-q[0], -q[1], -q[2], q[3]])


def log(q: FloatArray) -> FloatArray:
    """The rotation vector of ``q`` along the shortest path (angle in [0, pi]), radians.

    ``q`` and ``-q`` give the same vector.
    """
    if q[3] < 0.0:
        q = -q
    v = q[:3]
    s = float(np.linalg.norm(v))
    if s < _SMALL:
        small: FloatArray = 2.0 * v  # 2 atan2(s, w) / s -> 2 / w, w -> 1
        return small
    angle = 2.0 * math.atan2(s, float(q[3]))
    vector: FloatArray = v * (angle / s)
    return vector


def exp(rotation_vector: npt.ArrayLike) -> FloatArray:
    """The unit quaternion of a rotation vector (axis times angle, radians)."""
    r = np.asarray(rotation_vector, dtype=np.float64).reshape(3)
    angle = float(np.linalg.norm(r))
    if angle < _SMALL:
        q = np.array([0.5 * r[0], 0.5 * r[1], 0.5 * r[2], 1.0])
        unit: FloatArray = q / np.linalg.norm(q)
        return unit
    s = math.sin(0.5 * angle) / angle
    return np.array([r[0] * s, r[1] * s, r[2] * s, math.cos(0.5 * angle)])


def cross(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """``a x b`` of two 3-vectors (``numpy.cross`` without its per-call overhead, ~20x)."""
    ax, ay, az = np.asarray(a, dtype=np.float64).reshape(3).tolist()
    bx, by, bz = np.asarray(b, dtype=np.float64).reshape(3).tolist()
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def rotate(q: FloatArray, vector: npt.ArrayLike) -> FloatArray:
    """``vector`` rotated by ``q`` (``R(q) v``)."""
    v = np.asarray(vector, dtype=np.float64).reshape(3)
    u = q[:3]
    t = 2.0 * cross(u, v)
    rotated: FloatArray = v + q[3] * t + cross(u, t)
    return rotated


def orientation_error(setpoint_xyzw: FloatArray, orientation_xyzw: FloatArray) -> FloatArray:
    """``log(q* q^-1)``: the base-frame rotation vector from ``q`` to ``q*``, radians."""
    return log(multiply(setpoint_xyzw, conjugate(orientation_xyzw)))


def angle_between(a_xyzw: FloatArray, b_xyzw: FloatArray) -> float:
    """The angle of the shortest rotation between two orientations, radians, in [0, pi]."""
    dot = min(1.0, abs(float(a_xyzw @ b_xyzw)))
    return 2.0 * math.acos(dot)


def pose_error(
    setpoint_m: npt.ArrayLike,
    setpoint_xyzw: FloatArray,
    position_m: npt.ArrayLike,
    orientation_xyzw: FloatArray,
) -> FloatArray:
    """``e = (x* - x, log(q* q^-1))``, shape (6,): metres and radians, base frame."""
    error = np.empty(6)
    error[:3] = np.asarray(setpoint_m, dtype=np.float64).reshape(3) - np.asarray(
        position_m, dtype=np.float64
    ).reshape(3)
    error[3:] = orientation_error(setpoint_xyzw, orientation_xyzw)
    return error


def command_wrench(
    stiffness: FloatArray,
    damping: FloatArray,
    error: FloatArray,
    twist: npt.ArrayLike,
) -> FloatArray:
    """``w = K e - D (v, omega)``, shape (6,): force (N) and torque about the point (N m).

    Parameters
    ----------
    stiffness, damping
        Shape (6, 6): ``K`` (N/m, N m/rad; the off-diagonal blocks couple them) and ``D``.
    error
        Shape (6,): :func:`pose_error`.
    twist
        Shape (6,): the reference point's velocity (m/s) and the angular velocity (rad/s),
        base frame.
    """
    wrench: FloatArray = stiffness @ error - damping @ np.asarray(twist, dtype=np.float64)
    return wrench


__all__ = [
    "QUATERNION_NORM_TOLERANCE",
    "angle_between",
    "command_wrench",
    "conjugate",
    "cross",
    "exp",
    "log",
    "multiply",
    "orientation_error",
    "pose_error",
    "rotate",
    "unit_quaternion",
]
