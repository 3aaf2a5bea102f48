"""Frames: checks at the boundary, rotation and pose composition, interpolation of poses.

Naming: ``a_from_b`` takes vectors written in frame ``b`` to frame ``a``; a pose
``(a_from_b_xyzw, a_from_b_m)`` maps a point as ``p_a = R(a_from_b) p_b + a_from_b_m``
(``a_from_b_m`` is the origin of ``b`` written in ``a``, metres). Rotations are unit
quaternions ``(x, y, z, w)``, shape (N, 4) or (4,); one rotation broadcasts against N.
The arithmetic is :class:`scipy.spatial.transform.Rotation`'s.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation, Slerp

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.schemas.arrays import UNIT_TOLERANCE, FloatArray, IntArray


def check_vectors(values: npt.ArrayLike, name: str, *, length: int | None = None) -> FloatArray:
    """Return ``values`` as a float64 array of shape (N, 3) (a single (3,) becomes (1, 3)).

    Parameters
    ----------
    values
        Array-like of 3-vectors.
    name
        Used in messages.
    length
        If given, the required N.

    Raises
    ------
    InvalidDemonstrationError
        If the shape is wrong or a value is not finite; names the first bad sample.
    """
    array = np.atleast_2d(np.asarray(values, dtype=np.float64))
    if array.ndim != 2 or array.shape[1] != 3:
        raise InvalidDemonstrationError(f"{name}: expected shape (N, 3), got {array.shape}")
    if length is not None and array.shape[0] != length:
        raise InvalidDemonstrationError(f"{name}: expected {length} samples, got {len(array)}")
    finite = np.isfinite(array).all(axis=1)
    if not finite.all():
        index = int(np.flatnonzero(~finite)[0])
        raise InvalidDemonstrationError(f"{name}: sample {index} is not finite")
    return array


def check_quaternions(values: npt.ArrayLike, name: str, *, length: int | None = None) -> FloatArray:
    """Return unit quaternions ``(x, y, z, w)`` of shape (N, 4), normalised.

    Raises
    ------
    InvalidDemonstrationError
        If the shape is wrong, a value is not finite, or a norm is further than
        ``UNIT_TOLERANCE`` from 1; names the first bad sample.
    """
    array = np.atleast_2d(np.asarray(values, dtype=np.float64))
    if array.ndim != 2 or array.shape[1] != 4:
        raise InvalidDemonstrationError(f"{name}: expected shape (N, 4), got {array.shape}")
    if length is not None and array.shape[0] != length:
        raise InvalidDemonstrationError(f"{name}: expected {length} samples, got {len(array)}")
    norms = np.linalg.norm(array, axis=1)
    bad = ~np.isfinite(norms) | (np.abs(norms - 1.0) > UNIT_TOLERANCE)
    if bad.any():
        index = int(np.flatnonzero(bad)[0])
        raise InvalidDemonstrationError(
            f"{name}: sample {index} is not a unit quaternion (norm {norms[index]:.6g})"
        )
    return np.asarray(array / norms[:, None], dtype=np.float64)


def check_times(t_ns: npt.ArrayLike, name: str) -> IntArray:
    """Return timestamps (ns) as int64 of shape (N,), N >= 1, strictly increasing.

    Raises
    ------
    InvalidDemonstrationError
        If they are not 1-D integers or do not increase; names the first bad sample.
    """
    array = np.asarray(t_ns)
    if array.ndim != 1 or array.size == 0 or not np.issubdtype(array.dtype, np.integer):
        raise InvalidDemonstrationError(f"{name}: expected N >= 1 integer nanoseconds")
    steps = np.diff(array)
    if (steps <= 0).any():
        index = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise InvalidDemonstrationError(f"{name}: timestamps must increase (sample {index})")
    return array.astype(np.int64)


def rotations(xyzw: npt.ArrayLike) -> Rotation:
    """A :class:`~scipy.spatial.transform.Rotation` stack from quaternions (N, 4) or (4,)."""
    # A copy: scipy's Cython code refuses read-only buffers (such as schema arrays).
    return Rotation.from_quat(np.array(np.atleast_2d(xyzw), dtype=np.float64))


def quaternions(rotation: Rotation) -> FloatArray:
    """Quaternions ``(x, y, z, w)`` of a rotation stack, shape (N, 4)."""
    return np.atleast_2d(np.asarray(rotation.as_quat(), dtype=np.float64))


def quaternions_from_wxyz(wxyz: npt.ArrayLike) -> FloatArray:
    """Reorder quaternions from ``(w, x, y, z)`` (N, 4) to ``(x, y, z, w)`` (N, 4)."""
    array = np.atleast_2d(np.asarray(wxyz, dtype=np.float64))
    return np.asarray(array[:, [1, 2, 3, 0]], dtype=np.float64)


def compose_rotations(a_from_b_xyzw: npt.ArrayLike, b_from_c_xyzw: npt.ArrayLike) -> FloatArray:
    """``a_from_c = a_from_b * b_from_c`` as quaternions (N, 4)."""
    return quaternions(rotations(a_from_b_xyzw) * rotations(b_from_c_xyzw))


def invert_rotations(a_from_b_xyzw: npt.ArrayLike) -> FloatArray:
    """``b_from_a``, the inverse of ``a_from_b``, as quaternions (N, 4)."""
    return quaternions(rotations(a_from_b_xyzw).inv())


def rotate_vectors(a_from_b_xyzw: npt.ArrayLike, vectors_b: npt.ArrayLike) -> FloatArray:
    """Vectors written in ``b`` (N, 3), written in ``a`` (N, 3); units unchanged."""
    rotated = rotations(a_from_b_xyzw).apply(np.array(np.atleast_2d(vectors_b), dtype=np.float64))
    return np.atleast_2d(np.asarray(rotated, dtype=np.float64))


def transform_points(
    a_from_b_xyzw: npt.ArrayLike, a_from_b_m: npt.ArrayLike, points_b_m: npt.ArrayLike
) -> FloatArray:
    """Points written in ``b`` (N, 3), m, written in ``a``: ``R(a_from_b) p_b + a_from_b_m``."""
    origin = np.atleast_2d(np.asarray(a_from_b_m, dtype=np.float64))
    return np.asarray(rotate_vectors(a_from_b_xyzw, points_b_m) + origin, dtype=np.float64)


def compose_poses(
    a_from_b_xyzw: npt.ArrayLike,
    a_from_b_m: npt.ArrayLike,
    b_from_c_xyzw: npt.ArrayLike,
    b_from_c_m: npt.ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Pose ``a_from_c`` from poses ``a_from_b`` and ``b_from_c``.

    Parameters
    ----------
    a_from_b_xyzw, a_from_b_m
        Shapes (N, 4) or (4,), and (N, 3) or (3,) in m.
    b_from_c_xyzw, b_from_c_m
        The same shapes (N or 1).

    Returns
    -------
    a_from_c_xyzw, a_from_c_m
        Shapes (N, 4) and (N, 3), m: ``R_ac = R_ab R_bc``, ``t_ac = R_ab t_bc + t_ab``.
    """
    rotation = rotations(a_from_b_xyzw) * rotations(b_from_c_xyzw)
    origin = transform_points(a_from_b_xyzw, a_from_b_m, b_from_c_m)
    return quaternions(rotation), origin


def invert_poses(
    a_from_b_xyzw: npt.ArrayLike, a_from_b_m: npt.ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Pose ``b_from_a`` of pose ``a_from_b``: ``R_ba = R_ab^T``, ``t_ba = -R_ab^T t_ab``."""
    inverse = rotations(a_from_b_xyzw).inv()
    origin = -np.atleast_2d(inverse.apply(np.array(np.atleast_2d(a_from_b_m), dtype=np.float64)))
    return quaternions(inverse), np.asarray(origin, dtype=np.float64)


def continuous_quaternions(xyzw: npt.ArrayLike) -> FloatArray:
    """Flip signs so that consecutive quaternions (N, 4) are within 90 degrees (q ~ -q)."""
    array = np.array(np.atleast_2d(xyzw), dtype=np.float64)
    if len(array) < 2:
        return array
    flips = np.einsum("ij,ij->i", array[1:], array[:-1]) < 0.0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
    return np.asarray(array * sign[:, None], dtype=np.float64)


def interpolate_rotations(t_ns: IntArray, xyzw: FloatArray, at_ns: IntArray) -> FloatArray:
    """Orientations at ``at_ns`` by spherical linear interpolation, held at the ends.

    Parameters
    ----------
    t_ns
        Shape (N,), int64, strictly increasing: the samples' times.
    xyzw
        Shape (N, 4): unit quaternions.
    at_ns
        Shape (K,), int64: where to evaluate; times outside ``[t_ns[0], t_ns[-1]]`` get the
        nearest end sample.

    Returns
    -------
    numpy.ndarray
        Shape (K, 4), unit quaternions.
    """
    if len(t_ns) == 1:
        return np.repeat(np.atleast_2d(xyzw), len(at_ns), axis=0)
    start = int(t_ns[0])
    times = (t_ns - start).astype(np.float64)
    at = np.clip((at_ns - start).astype(np.float64), times[0], times[-1])
    return quaternions(Slerp(times, rotations(xyzw))(at))


def interpolate_positions(t_ns: IntArray, position_m: FloatArray, at_ns: IntArray) -> FloatArray:
    """Positions (N, 3) sampled at ``t_ns``, linearly interpolated at ``at_ns`` (K, 3), held."""
    start = int(t_ns[0])
    times = (t_ns - start).astype(np.float64)
    at = (at_ns - start).astype(np.float64)
    return np.stack([np.interp(at, times, position_m[:, axis]) for axis in range(3)], axis=-1)
