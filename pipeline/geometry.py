"""Rotations and the azimuthal equidistant projection of unit vectors (Algs. 2 and 3).

Angular coordinates ``theta`` of a unit vector ``p`` (in a frame whose +z is the centre of
the projection) are ``theta = r (cos gamma, sin gamma)`` with ``r = arccos(p_z)`` the angle
from +z and ``gamma = atan2(p_y, p_x)``: the azimuthal equidistant projection, in radians.
"""

from __future__ import annotations

import numpy as np

from cprim.schemas.arrays import FloatArray

_Z = np.array([0.0, 0.0, 1.0])
#: Rotation by pi about x: maps -z to +z, used to keep Rodrigues' formula well conditioned.
_FLIP_X = np.diag([1.0, -1.0, -1.0])


def normalize(vectors: FloatArray) -> FloatArray:
    """Return ``vectors`` (shape (..., 3)) scaled to unit length along the last axis."""
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.asarray(vectors / norms, dtype=np.float64)


def _rodrigues_to_z(unit: FloatArray) -> FloatArray:
    # Minimal rotation taking ``unit`` to +z; valid while unit . z > -1 (here: >= 0).
    k = np.cross(unit, _Z)
    c = float(unit @ _Z)
    k_cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.asarray(np.eye(3) + k_cross + k_cross @ k_cross / (1.0 + c), dtype=np.float64)


def rotation_to_z(vector: FloatArray) -> FloatArray:
    """Rotation matrix ``R`` with ``R @ unit(vector) == +z``.

    Uses Rodrigues' formula for the minimal rotation. For vectors in the lower hemisphere
    (including exactly ``-z``, where the minimal rotation is not unique) it first turns the
    vector by pi about x, so that the formula never divides by ``1 + cos`` near zero.

    Parameters
    ----------
    vector
        Shape (3,), any non-zero length.

    Returns
    -------
    numpy.ndarray
        Shape (3, 3), a proper rotation (orthonormal, determinant +1).
    """
    unit = vector / np.linalg.norm(vector)
    if unit[2] >= 0.0:
        return _rodrigues_to_z(unit)
    return _rodrigues_to_z(_FLIP_X @ unit) @ _FLIP_X


def vectors_to_angles(vectors: FloatArray) -> FloatArray:
    """Algorithm 2: unit vectors to angular coordinates (azimuthal equidistant, radians).

    Parameters
    ----------
    vectors
        Shape (..., 3), any non-zero length (normalised here).

    Returns
    -------
    numpy.ndarray
        Shape (..., 2): ``theta = r (cos gamma, sin gamma)``, ``r`` in [0, pi].
    """
    unit = normalize(vectors)
    planar = np.hypot(unit[..., 0], unit[..., 1])
    # atan2 is accurate near both poles, where arccos(p_z) loses digits.
    r = np.arctan2(planar, unit[..., 2])
    on_axis = planar < 1e-150  # also keeps r / planar finite for subnormal inputs
    scale = np.divide(r, planar, out=np.zeros_like(r), where=~on_axis)
    # On the axis gamma is undefined: +z maps to 0 and -z to (pi, 0), a point of the circle
    # of radius pi that is the antipode's image (the projection is singular there).
    theta_x = np.where(on_axis, r, unit[..., 0] * scale)
    return np.stack([theta_x, unit[..., 1] * scale], axis=-1)


def angles_to_vectors(theta: FloatArray) -> FloatArray:
    """The inverse of :func:`vectors_to_angles` (the corrected Algorithm 3).

    ``rho = |theta|``, ``p = (sin rho theta_x / rho, sin rho theta_y / rho, cos rho)``.
    (The printed Alg. 3 takes ``p_z = arccos(cos rho)``, which is not its inverse.)

    Parameters
    ----------
    theta
        Shape (..., 2), radians.

    Returns
    -------
    numpy.ndarray
        Shape (..., 3), unit vectors.
    """
    rho = np.hypot(theta[..., 0], theta[..., 1])
    sin_over_rho = np.sinc(rho / np.pi)  # sin(rho) / rho, 1 at rho = 0
    return np.stack(
        [theta[..., 0] * sin_over_rho, theta[..., 1] * sin_over_rho, np.cos(rho)], axis=-1
    )


def great_circle_points(start: FloatArray, end: FloatArray, count: int) -> FloatArray:
    """Points along the shorter great-circle arc from ``start`` to ``end`` (end excluded).

    Parameters
    ----------
    start, end
        Shape (W, 3), unit vectors, not antipodal.
    count
        Points per arc.

    Returns
    -------
    numpy.ndarray
        Shape (W, count, 3), unit vectors; the first is ``start``.
    """
    t = np.arange(count, dtype=np.float64) / count
    cos_omega = np.clip(np.einsum("wi,wi->w", start, end), -1.0, 1.0)
    omega = np.arccos(cos_omega)[:, None]
    sin_omega = np.sin(omega)
    small = sin_omega < 1e-9
    safe = np.where(small, 1.0, sin_omega)
    w_start = np.where(small, 1.0 - t, np.sin((1.0 - t) * omega) / safe)
    w_end = np.where(small, t, np.sin(t * omega) / safe)
    points = w_start[..., None] * start[:, None, :] + w_end[..., None] * end[:, None, :]
    return normalize(points)


def angle_between_deg(a: FloatArray, b: FloatArray) -> FloatArray:
    """Angle between vectors along the last axis, degrees (shape: broadcast of a and b)."""
    cross = np.linalg.norm(np.cross(a, b), axis=-1)
    dot = np.sum(a * b, axis=-1)
    return np.asarray(np.degrees(np.arctan2(cross, dot)), dtype=np.float64)
