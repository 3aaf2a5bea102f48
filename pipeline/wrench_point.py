"""Refer the motion and the wrench of a demonstration to a point fixed on the tool.

docs/algorithm.md#the-reference-point. A demonstration's pose is the tool frame's origin
``r_s`` in the base frame, and its torque is about that origin (``schemas.Demonstration``,
``pipeline.compensation``: the tool tip for a tool model). The reference point ``p``, the
centre of compliance, is fixed in the tool frame; in the base frame it is
``r_p = r_s + R p``. Then, with ``f`` the contact force and ``omega`` the angular velocity:

- the force is the same at every point: ``f_p = f``;
- the torque about ``r_p`` is ``tau_p = tau_s + (r_s - r_p) x f = tau_s - (R p) x f``: a
  force through ``r_p`` makes no torque about it;
- the angular velocity is the same at every point: ``omega_p = omega``;
- the velocity of ``r_p`` is ``v_p = v_s + omega x (R p)``: a turn about ``r_p`` does not
  move it.

So a reference point at the contact separates the two parts: a turn about the point does not
show as a translation, and a force at the point does not show as a torque.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.frames import interpolate_rotations, rotate_vectors
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray


def torque_about(
    torque_nm: FloatArray, force_n: FloatArray, from_point_m: FloatArray, to_point_m: FloatArray
) -> FloatArray:
    """Move a torque from one point to another: ``tau_b = tau_a + (r_a - r_b) x f``.

    Parameters
    ----------
    torque_nm, force_n
        Shapes (M, 3): the torque about ``from_point_m`` and the force, base frame.
    from_point_m, to_point_m
        Shapes (M, 3) or (3,): the points, metres, base frame.

    Returns
    -------
    numpy.ndarray
        Shape (M, 3): the torque about ``to_point_m``, N m.
    """
    lever = np.asarray(from_point_m, dtype=np.float64) - np.asarray(to_point_m, dtype=np.float64)
    return np.asarray(torque_nm + np.cross(lever, force_n), dtype=np.float64)


def check_reference_point(reference_point_m: npt.ArrayLike) -> FloatArray:
    """The reference point as a finite (3,) array, metres, tool frame.

    Raises
    ------
    InvalidDemonstrationError
        Naming the value when it is not three finite numbers.
    """
    try:
        point = np.asarray(reference_point_m, dtype=np.float64)
    except (TypeError, ValueError):
        point = np.full(1, np.nan)
    if point.shape != (3,) or not np.isfinite(point).all():
        raise InvalidDemonstrationError(
            f"reference_point_m must be three finite numbers (x, y, z in the tool frame, "
            f"metres), got {reference_point_m!r}"
        )
    return point


def at_reference_point(
    demonstration: Demonstration, reference_point_m: npt.ArrayLike
) -> Demonstration:
    """The demonstration with its position and torque referred to the reference point.

    Parameters
    ----------
    demonstration
        With ``orientation_xyzw`` and ``torque_nm``.
    reference_point_m
        Shape (3,): the point, tool frame, metres. ``(0, 0, 0)`` returns the
        demonstration unchanged.

    Returns
    -------
    Demonstration
        ``position_m`` is ``r_p`` at the pose times; ``torque_nm`` is ``tau_p`` at the
        wrench times (the orientation interpolated there by slerp); forces, orientations
        and stamps unchanged.

    Raises
    ------
    InvalidDemonstrationError
        The demonstration has no orientation or no torque.
    """
    point = check_reference_point(reference_point_m)
    where = demonstration.source or "demonstration"
    if demonstration.orientation_xyzw is None or demonstration.torque_nm is None:
        missing = "orientation" if demonstration.orientation_xyzw is None else "torque"
        raise InvalidDemonstrationError(
            f"{where}: has no {missing}: the rotation is learned from orientations and torques"
        )
    if not point.any():
        return demonstration
    orientation = demonstration.orientation_xyzw
    arm_pose = rotate_vectors(orientation, np.broadcast_to(point, (len(orientation), 3)))
    at_wrench = interpolate_rotations(
        demonstration.pose_t_ns, orientation, demonstration.wrench_t_ns
    )
    arm_wrench = rotate_vectors(at_wrench, np.broadcast_to(point, (len(at_wrench), 3)))
    torque = torque_about(
        demonstration.torque_nm, demonstration.force_n, 0.0 * arm_wrench, arm_wrench
    )
    return demonstration.model_copy(
        update={"position_m": demonstration.position_m + arm_pose, "torque_nm": torque}
    )
