"""What the peg robot's ``sim/status`` says about the peg (:mod:`services.sim.robot_peg`).

:func:`peg_status` reads the cell: ``position_m`` and ``velocity_m_s`` of the tool origin
(the sensor), ``orientation_xyzw``, ``tip_m``, ``angular_velocity_rad_s`` (base frame),
``force_command_n`` at the tip and ``torque_command_nm`` (the hand's applied wrench at the
last step), ``distance_to_goal_m`` of the tip to its seated position (``None`` without a
goal), ``tilt_deg`` (the peg's axis from the goal axis), ``yaw_error_deg`` (the square
peg's) and ``angle_to_goal_deg`` (:func:`angle_to_goal_deg`). The robot adds its own keys
(mode, counters, command ages, the teaching session).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from cprim.services.robotbus import pose_law
from cprim.services.sim.peg import PegCell
from cprim.services.sim.peg_scenes import PegScene


def angle_to_goal_deg(scene: PegScene, orientation_xyzw: np.ndarray) -> float:
    """The smallest rotation onto a seated orientation, degrees.

    The tilt from the goal axis; for the square peg (a yaw period) the nearest of its
    seated yaws.
    """
    tilt = scene.tilt_deg(orientation_xyzw)
    if scene.yaw_period_deg is None:
        return tilt
    period = math.radians(scene.yaw_period_deg)
    turns = round(2.0 * math.pi / period)
    return min(
        math.degrees(pose_law.angle_between(pose_law.exp([0.0, 0.0, k * period]), orientation_xyzw))
        for k in range(turns)
    )


def peg_status(cell: PegCell, scene: PegScene) -> dict[str, Any]:
    """The peg's part of the status body (module docstring)."""
    orientation = cell.orientation_xyzw
    omega = cell.angular_velocity_rad_s
    lever = cell.sensor_m - cell.tip_m
    distance = scene.goal_distance_m(cell.tip_m)
    applied = cell.data.xfrc_applied[cell.model.body("hand").id]
    return {
        "position_m": cell.sensor_m.tolist(),
        "orientation_xyzw": orientation.tolist(),
        "tip_m": cell.tip_m.tolist(),
        "velocity_m_s": (cell.velocity_m_s + np.cross(omega, lever)).tolist(),
        "angular_velocity_rad_s": omega.tolist(),
        "force_command_n": applied[0:3].tolist(),
        "torque_command_nm": applied[3:6].tolist(),
        "distance_to_goal_m": None if math.isnan(distance) else distance,
        "tilt_deg": scene.tilt_deg(orientation),
        "yaw_error_deg": scene.yaw_error_deg(orientation),
        "angle_to_goal_deg": angle_to_goal_deg(scene, orientation),
    }


__all__ = ["angle_to_goal_deg", "peg_status"]
