"""Wrench compensation as reusable steps: gravity, bias, sensor -> tool -> base.

The raw reading of a wrist force/torque sensor, in the sensor frame, is modelled as
``measured = contact + weight + bias``: the weight of what the sensor carries,
``mass * g_sensor`` at the centre of gravity, turns with the sensor; the bias is constant.
Each step is a function on arrays; :func:`apply_tool` chains them with a
:class:`~schemas.tool.ToolModel` and returns the tool tip's poses and the contact wrench in
the base frame (the force the environment exerts on the tool; torque about the tool tip).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.frames import (
    check_quaternions,
    check_times,
    check_vectors,
    compose_poses,
    compose_rotations,
    interpolate_rotations,
    invert_rotations,
    rotate_vectors,
)
from cprim.schemas.arrays import FloatArray, IntArray
from cprim.schemas.demonstration import Demonstration
from cprim.schemas.tool import ToolModel

Wrench = tuple[FloatArray, FloatArray]
#: A "still" period for bias estimation may span at most this much tool travel, m.
STILL_TRAVEL_M = 0.005


def gravity_in_sensor(
    base_from_sensor_xyzw: FloatArray, gravity_base_m_s2: npt.ArrayLike
) -> FloatArray:
    """Gravity written in the sensor frame, (N, 3) m/s^2, from sensor orientations (N, 4)."""
    gravity = check_vectors(gravity_base_m_s2, "gravity_base_m_s2", length=1)
    return rotate_vectors(invert_rotations(base_from_sensor_xyzw), gravity)


def gravity_wrench(
    gravity_sensor_m_s2: FloatArray, mass_kg: float, center_of_gravity_m: npt.ArrayLike
) -> Wrench:
    """The weight's wrench on the sensor, in the sensor frame.

    Parameters
    ----------
    gravity_sensor_m_s2
        Shape (N, 3): gravity in the sensor frame, m/s^2.
    mass_kg
        The carried mass, kg.
    center_of_gravity_m
        Shape (3,): its centre of gravity in the sensor frame, m.

    Returns
    -------
    force_n, torque_nm
        Shapes (N, 3): ``F = m g`` (N) and ``T = c x F`` (N m, about the sensor origin).
    """
    force_n = mass_kg * check_vectors(gravity_sensor_m_s2, "gravity_sensor_m_s2")
    cog = check_vectors(center_of_gravity_m, "center_of_gravity_m", length=1)
    return force_n, np.cross(cog, force_n)


def remove_gravity(
    force_sensor_n: FloatArray,
    torque_sensor_nm: FloatArray,
    gravity_sensor_m_s2: FloatArray,
    *,
    mass_kg: float,
    center_of_gravity_m: npt.ArrayLike,
) -> Wrench:
    """Subtract the weight's wrench (:func:`gravity_wrench`) from a reading; shapes (N, 3)."""
    weight_n, weight_nm = gravity_wrench(gravity_sensor_m_s2, mass_kg, center_of_gravity_m)
    return force_sensor_n - weight_n, torque_sensor_nm - weight_nm


def remove_bias(
    force_sensor_n: FloatArray,
    torque_sensor_nm: FloatArray,
    force_bias_n: npt.ArrayLike,
    torque_bias_nm: npt.ArrayLike,
) -> Wrench:
    """Subtract a constant bias (3,) N and N m from a reading (N, 3), sensor frame."""
    force_bias = check_vectors(force_bias_n, "force_bias_n", length=1)
    torque_bias = check_vectors(torque_bias_nm, "torque_bias_nm", length=1)
    return force_sensor_n - force_bias, torque_sensor_nm - torque_bias


def estimate_bias(
    force_sensor_n: FloatArray,
    torque_sensor_nm: FloatArray,
    gravity_sensor_m_s2: FloatArray,
    still: np.ndarray,
    *,
    mass_kg: float,
    center_of_gravity_m: npt.ArrayLike,
) -> Wrench:
    """The bias as the mean of ``reading - weight`` over samples where nothing touches the tool.

    Parameters
    ----------
    force_sensor_n, torque_sensor_nm, gravity_sensor_m_s2
        Shapes (N, 3), sensor frame.
    still
        Shape (N,), bool: the samples of a still, contact-free period.
    mass_kg, center_of_gravity_m
        As in :func:`gravity_wrench`.

    Returns
    -------
    force_bias_n, torque_bias_nm
        Shapes (3,).

    Raises
    ------
    InvalidDemonstrationError
        If ``still`` selects no sample.
    """
    if not np.any(still):
        raise InvalidDemonstrationError("bias estimation: no sample in the still period")
    force_n, torque_nm = remove_gravity(
        force_sensor_n[still],
        torque_sensor_nm[still],
        gravity_sensor_m_s2[still],
        mass_kg=mass_kg,
        center_of_gravity_m=center_of_gravity_m,
    )
    return force_n.mean(axis=0), torque_nm.mean(axis=0)


def wrench_at_tool(
    force_sensor_n: FloatArray,
    torque_sensor_nm: FloatArray,
    sensor_from_tool_xyzw: npt.ArrayLike,
    sensor_from_tool_m: npt.ArrayLike,
) -> Wrench:
    """Move a wrench from the sensor to the tool tip, written in the tool frame.

    ``T_tip = T_sensor - p x F`` with ``p`` the tip in the sensor frame, then both rotated by
    ``tool_from_sensor``.

    Returns
    -------
    force_tool_n, torque_tool_nm
        Shapes (N, 3): N, and N m about the tool origin.
    """
    tip = check_vectors(sensor_from_tool_m, "sensor_from_tool_m", length=1)
    tool_from_sensor = invert_rotations(check_quaternions(sensor_from_tool_xyzw, "rotation"))
    torque_tip = torque_sensor_nm - np.cross(tip, force_sensor_n)
    return (
        rotate_vectors(tool_from_sensor, force_sensor_n),
        rotate_vectors(tool_from_sensor, torque_tip),
    )


def wrench_to_base(
    force_tool_n: FloatArray, torque_tool_nm: FloatArray, base_from_tool_xyzw: FloatArray
) -> Wrench:
    """Rotate a wrench (N, 3) from the tool frame to the base frame (reference point kept)."""
    return (
        rotate_vectors(base_from_tool_xyzw, force_tool_n),
        rotate_vectors(base_from_tool_xyzw, torque_tool_nm),
    )


@dataclass(frozen=True)
class ToolStreams:
    """The tool tip's poses and the contact wrench, in the base frame.

    Attributes
    ----------
    position_base_m, orientation_base_xyzw
        Shapes (N, 3) and (N, 4): the tool tip, at the pose times.
    force_base_n, torque_base_nm
        Shapes (M, 3): contact force on the tool (N) and torque about the tip (N m), at the
        wrench times.
    force_bias_n, torque_bias_nm
        Shapes (3,): the bias removed (given, or estimated).
    """

    position_base_m: FloatArray
    orientation_base_xyzw: FloatArray
    force_base_n: FloatArray
    torque_base_nm: FloatArray
    force_bias_n: FloatArray
    torque_bias_nm: FloatArray


def _still_bias(
    tool: ToolModel,
    *,
    pose_t_ns: IntArray,
    position_base_m: FloatArray,
    wrench_t_ns: IntArray,
    reading: Wrench,
    gravity_sensor: FloatArray,
) -> Wrench:
    end_ns = int(wrench_t_ns[0]) + round(tool.bias_from_still_s * 1e9)
    in_pose = (pose_t_ns >= wrench_t_ns[0]) & (pose_t_ns <= end_ns)
    if in_pose.any():
        travel = np.ptp(position_base_m[in_pose], axis=0)
        if float(np.linalg.norm(travel)) > STILL_TRAVEL_M:
            raise InvalidDemonstrationError(
                f"bias from the first {tool.bias_from_still_s} s: the tool moves "
                f"{np.linalg.norm(travel) * 1e3:.1f} mm then (more than "
                f"{STILL_TRAVEL_M * 1e3:.0f} mm); shorten bias_from_still_s or give the bias"
            )
    still = wrench_t_ns <= end_ns
    return estimate_bias(
        *reading,
        gravity_sensor,
        still,
        mass_kg=tool.mass_kg,
        center_of_gravity_m=tool.center_of_gravity_m,
    )


def apply_tool(
    tool: ToolModel,
    *,
    pose_t_ns: IntArray,
    position_world_m: FloatArray,
    orientation_world_xyzw: FloatArray,
    wrench_t_ns: IntArray,
    force_sensor_n: FloatArray,
    torque_sensor_nm: FloatArray,
) -> ToolStreams:
    """Turn tracked poses and a raw sensor wrench into tool-tip poses and contact wrench.

    Parameters
    ----------
    tool
        The tool model.
    pose_t_ns
        Shape (N,), int64, increasing: pose times.
    position_world_m, orientation_world_xyzw
        Shapes (N, 3) m and (N, 4): the tracked frame in the world frame.
    wrench_t_ns
        Shape (M,), int64, increasing: wrench times.
    force_sensor_n, torque_sensor_nm
        Shapes (M, 3): the raw reading in the sensor frame, N and N m.

    Returns
    -------
    ToolStreams
        Orientation is interpolated (slerp, held at the ends) to the wrench times to turn
        gravity into the sensor frame and the wrench into the base frame.

    Raises
    ------
    InvalidDemonstrationError
        If shapes or sample counts disagree, a value is not finite, a quaternion is not
        unit, times do not increase, or a still-period bias is asked for while the tool moves.
    """
    pose_t_ns = check_times(pose_t_ns, "pose_t_ns")
    wrench_t_ns = check_times(wrench_t_ns, "wrench_t_ns")
    n, m = len(pose_t_ns), len(wrench_t_ns)
    position = check_vectors(position_world_m, "position_world_m", length=n)
    orientation = check_quaternions(orientation_world_xyzw, "orientation_world_xyzw", length=n)
    reading = (
        check_vectors(force_sensor_n, "force_sensor_n", length=m),
        check_vectors(torque_sensor_nm, "torque_sensor_nm", length=m),
    )
    base_from_tracked = compose_poses(
        tool.base_from_world_xyzw, tool.base_from_world_m, orientation, position
    )
    base_from_tool = compose_poses(
        *base_from_tracked, tool.tracked_from_tool_xyzw, tool.tracked_from_tool_m
    )
    base_from_tool_at_wrench = interpolate_rotations(pose_t_ns, base_from_tool[0], wrench_t_ns)
    base_from_sensor = compose_rotations(
        base_from_tool_at_wrench, invert_rotations(tool.sensor_from_tool_xyzw)
    )
    gravity_sensor = gravity_in_sensor(base_from_sensor, tool.gravity_base_m_s2)
    if tool.bias_from_still_s > 0.0:
        bias = _still_bias(
            tool,
            pose_t_ns=pose_t_ns,
            position_base_m=base_from_tool[1],
            wrench_t_ns=wrench_t_ns,
            reading=reading,
            gravity_sensor=gravity_sensor,
        )
    else:
        bias = (np.asarray(tool.force_bias_n), np.asarray(tool.torque_bias_nm))
    contact = remove_gravity(
        *remove_bias(*reading, *bias),
        gravity_sensor,
        mass_kg=tool.mass_kg,
        center_of_gravity_m=tool.center_of_gravity_m,
    )
    at_tool = wrench_at_tool(*contact, tool.sensor_from_tool_xyzw, tool.sensor_from_tool_m)
    force_base, torque_base = wrench_to_base(*at_tool, base_from_tool_at_wrench)
    return ToolStreams(
        position_base_m=base_from_tool[1],
        orientation_base_xyzw=base_from_tool[0],
        force_base_n=force_base,
        torque_base_nm=torque_base,
        force_bias_n=np.asarray(bias[0], dtype=np.float64).reshape(3),
        torque_bias_nm=np.asarray(bias[1], dtype=np.float64).reshape(3),
    )


def compensate_demonstration(demonstration: Demonstration, tool: ToolModel) -> Demonstration:
    """Apply :func:`apply_tool` to a demonstration whose streams are still raw.

    The demonstration's pose is taken as the tracked frame in the world frame and its
    wrench as the raw reading in the sensor frame (a missing torque counts as zero, and the
    result then has no torque either).

    Returns
    -------
    Demonstration
        Frame ``"base"``: the tool tip's poses and the contact wrench (see :class:`ToolStreams`).

    Raises
    ------
    InvalidDemonstrationError
        If the demonstration has no orientation (gravity cannot be turned into the sensor).
    """
    demo = demonstration
    where = demo.source or "demonstration"
    if demo.orientation_xyzw is None:
        raise InvalidDemonstrationError(
            f"{where}: the tool's weight cannot be compensated without orientations"
        )
    torque = demo.torque_nm if demo.torque_nm is not None else np.zeros_like(demo.force_n)
    streams = apply_tool(
        tool,
        pose_t_ns=demo.pose_t_ns,
        position_world_m=demo.position_m,
        orientation_world_xyzw=demo.orientation_xyzw,
        wrench_t_ns=demo.wrench_t_ns,
        force_sensor_n=demo.force_n,
        torque_sensor_nm=torque,
    )
    return Demonstration(
        frame_id="base",
        source=demo.source,
        pose_t_ns=demo.pose_t_ns,
        position_m=streams.position_base_m,
        orientation_xyzw=streams.orientation_base_xyzw,
        wrench_t_ns=demo.wrench_t_ns,
        force_n=streams.force_base_n,
        torque_nm=streams.torque_base_nm if demo.torque_nm is not None else None,
    )
