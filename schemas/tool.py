"""A force/torque sensor with a tool on it: mass, centre of gravity, frames and bias.

Frame names follow ``a_from_b``: a rotation ``a_from_b`` takes vectors written in frame ``b``
to frame ``a``; a translation ``a_from_b_m`` is the origin of ``b`` written in ``a``. So a
point ``p_b`` is ``p_a = R(a_from_b) p_b + a_from_b_m``.

Frames:

- ``sensor``: the load cell's frame, in which the raw wrench is measured;
- ``tool``: the tool-tip frame (the tool centre point, TCP), whose pose the demonstration
  reports and about which its torque is taken;
- ``tracked``: the frame whose pose the pose stream records (an optical tracker, the robot
  flange); the same as ``tool`` by default;
- ``world``: the frame the pose stream is written in;
- ``base``: the frame the demonstration is written in, z up (``base_from_world`` turns an odd
  world, such as a tracker's y-up one, into it).

Rotations are unit quaternions ``(x, y, z, w)``. In a JSON or TOML tool file a rotation may
also be given as ``{"axes": "ZX", "degrees": [-90, 225]}``: rotations about the frame's own
axes, composed left to right as written (``Rz(-90) Rx(225)``).
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from cprim.schemas.arrays import UNIT_TOLERANCE

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vector3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]

_AXES = {"x": 0, "y": 1, "z": 2}
_IDENTITY = (0.0, 0.0, 0.0, 1.0)
#: Standard gravity, m/s^2.
STANDARD_GRAVITY_M_S2 = 9.81


def _multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of two quaternions (x, y, z, w)."""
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


def quaternion_from_axes(axes: str, degrees: list[float] | tuple[float, ...]) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of rotations about the frame's own axes, left to right.

    Parameters
    ----------
    axes
        Axis letters, e.g. ``"ZX"`` (case ignored).
    degrees
        One angle per letter, degrees.

    Returns
    -------
    numpy.ndarray
        Shape (4,): ``R(axes[0], degrees[0]) R(axes[1], degrees[1]) ...``.

    Raises
    ------
    ValueError
        If a letter is not x, y or z, or the counts differ.
    """
    letters = axes.lower()
    if not letters or any(letter not in _AXES for letter in letters):
        raise ValueError(f"axes must be letters x, y, z (e.g. 'ZX'), got {axes!r}")
    if len(degrees) != len(letters):
        raise ValueError(f"axes {axes!r} need {len(letters)} angles, got {len(degrees)}")
    quaternion = np.array(_IDENTITY)
    for letter, angle in zip(letters, degrees, strict=True):
        half = np.radians(float(angle)) / 2.0
        step = np.zeros(4)
        step[_AXES[letter]] = np.sin(half)
        step[3] = np.cos(half)
        quaternion = _multiply(quaternion, step)
    return quaternion


def _rotation(value: Any) -> tuple[float, float, float, float]:
    """Accept a quaternion (x, y, z, w) or ``{"axes": ..., "degrees": [...]}``; normalise."""
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"axes", "degrees"})
        if unknown or "axes" not in value or "degrees" not in value:
            raise ValueError(
                f"a rotation table needs exactly 'axes' and 'degrees', got {sorted(value)}"
            )
        if not isinstance(value["axes"], str):
            raise ValueError(f"axes must be a string such as 'ZX', got {value['axes']!r}")
        try:
            angles = [float(angle) for angle in value["degrees"]]
        except (TypeError, ValueError):
            raise ValueError(
                f"degrees must be a list of numbers, got {value['degrees']!r}"
            ) from None
        quaternion = quaternion_from_axes(value["axes"], angles)
    else:
        try:
            quaternion = np.array(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"a rotation is 4 numbers (x, y, z, w), got {value!r}") from None
        if quaternion.shape != (4,) or not np.isfinite(quaternion).all():
            raise ValueError(f"a rotation is 4 finite numbers (x, y, z, w), got {value!r}")
        norm = float(np.linalg.norm(quaternion))
        if abs(norm - 1.0) > UNIT_TOLERANCE:
            raise ValueError(f"a rotation quaternion must be unit, its norm is {norm:.6g}")
        quaternion = quaternion / norm
    x, y, z, w = (float(c) for c in quaternion)
    return (x, y, z, w)


QuaternionXyzw = Annotated[
    tuple[FiniteFloat, FiniteFloat, FiniteFloat, FiniteFloat], BeforeValidator(_rotation)
]


class ToolModel(BaseModel):
    """What compensation needs to know about one robot's or hand tool's sensor and tool.

    The raw wrench is modelled as ``measured = contact + weight + bias`` in the sensor frame:
    ``weight = mass_kg * g_sensor`` acting at ``center_of_gravity_m``, with ``g_sensor`` the
    base-frame gravity turned into the sensor frame, and a constant ``bias``. Compensation
    removes weight and bias and returns the contact wrench: the force the environment
    exerts on the tool, in the base frame, with the torque about the tool tip.

    Attributes
    ----------
    name
        For messages and provenance.
    mass_kg
        Mass of everything the sensor carries (tool side), kg.
    center_of_gravity_m
        That mass's centre of gravity in the sensor frame, m.
    sensor_from_tool_xyzw, sensor_from_tool_m
        The tool-tip frame in the sensor frame (rotation; origin in m).
    tracked_from_tool_xyzw, tracked_from_tool_m
        The tool-tip frame in the frame the pose stream records (identity: the pose stream
        is the tool's).
    force_bias_n, torque_bias_nm
        Constant offset of the raw reading in the sensor frame (N; N m about the sensor
        origin), subtracted after the weight.
    bias_from_still_s
        If > 0, the bias is instead estimated from the first this many seconds of each
        recording, during which the tool must be still and touch nothing.
    gravity_base_m_s2
        Gravity in the base frame, m/s^2.
    base_from_world_xyzw, base_from_world_m
        The pose stream's world frame in the base frame (e.g. a y-up tracker world).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field("tool", min_length=1)
    mass_kg: FiniteFloat = Field(ge=0.0, le=1000.0)
    center_of_gravity_m: Vector3 = (0.0, 0.0, 0.0)
    sensor_from_tool_xyzw: QuaternionXyzw = _IDENTITY
    sensor_from_tool_m: Vector3 = (0.0, 0.0, 0.0)
    tracked_from_tool_xyzw: QuaternionXyzw = _IDENTITY
    tracked_from_tool_m: Vector3 = (0.0, 0.0, 0.0)
    force_bias_n: Vector3 = (0.0, 0.0, 0.0)
    torque_bias_nm: Vector3 = (0.0, 0.0, 0.0)
    bias_from_still_s: FiniteFloat = Field(0.0, ge=0.0, le=60.0)
    gravity_base_m_s2: Vector3 = (0.0, 0.0, -STANDARD_GRAVITY_M_S2)
    base_from_world_xyzw: QuaternionXyzw = _IDENTITY
    base_from_world_m: Vector3 = (0.0, 0.0, 0.0)
