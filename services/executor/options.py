"""The executor's choices that a primitive record does not make, and why a motion stopped.

:class:`ControllerOptions` holds the set-point cap, the compliant axes' damping and the
executor's safety limits (its own force cap, the workspace box, the stale-state limit);
:class:`StopReason` names the rule that ended a motion. Units: metres, newtons, seconds;
vectors in the robot's base frame.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from cprim.schemas.arrays import Vec3

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vector3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]


class StopReason(StrEnum):
    """Which stop rule ended a motion."""

    FORCE_LIMIT = "force_limit"
    TORQUE_LIMIT = "torque_limit"
    TIME_LIMIT = "time_limit"
    TRAVEL = "travel"
    TURN = "turn"
    STALL = "stall"
    WORKSPACE = "workspace"
    STALE_STATE = "stale_state"
    INTERRUPTED = "interrupted"


class ControllerOptions(BaseModel):
    """Choices of the executor that the primitive record does not make.

    Attributes
    ----------
    setpoint_force_cap_share
        The set-point stops advancing while its spring force would exceed this share of
        the record's ``force_limit_n``; so the spring alone never reaches the force limit,
        which stays a safety stop for forces the controller did not command.
    compliant_damping_share
        Damping of a compliant axis as a share of the stiff axes' ``2 zeta sqrt(k m)``.
    max_force_n
        The executor's own force limit, newtons: the motion stops above
        ``min(force_limit_n, max_force_n)`` (``None``: the record's alone).
    workspace_min_m, workspace_max_m
        Corners of the workspace, an axis-aligned box in the base frame, metres: the
        motion stops when the tool leaves it, and the set-point never advances out of it.
    stale_s
        Remote control (``ImpedanceController.advance``) stops when the state's stamps
        jump by more than this, seconds (the backend also stops when no state arrived).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    setpoint_force_cap_share: float = Field(0.5, gt=0.0, le=1.0)
    compliant_damping_share: float = Field(1.0, ge=0.0, le=10.0)
    max_force_n: float | None = Field(None, gt=0.0, le=1e4, allow_inf_nan=False)
    workspace_min_m: Vector3 = (-1.0, -1.0, -1.0)
    workspace_max_m: Vector3 = (1.0, 1.0, 1.0)
    stale_s: float = Field(0.1, gt=0.0, le=10.0)

    @model_validator(mode="after")
    def _box(self) -> ControllerOptions:
        for axis, (low, high) in enumerate(
            zip(self.workspace_min_m, self.workspace_max_m, strict=True)
        ):
            if low >= high:
                raise ValueError(
                    f"workspace_min_m[{axis}]={low:g} is not below workspace_max_m[{axis}]={high:g}"
                )
        return self

    @property
    def workspace(self) -> tuple[Vec3, Vec3]:
        """The workspace's lower and upper corners, metres, base frame."""
        return self.workspace_min_m, self.workspace_max_m


class RotationOptions(BaseModel):
    """The executor's choices for the rotational part of a 6-D primitive (units: N m, rad, s).

    Attributes
    ----------
    setpoint_torque_cap_share
        The orientation set-point stops turning while its spring torque would exceed this
        share of the torque limit (as ``setpoint_force_cap_share`` for the force).
    max_torque_nm
        The executor's own torque limit: the motion stops above
        ``min(torque_limit_nm, max_torque_nm)`` (``None``: the record's alone).
    hold_stall_rad_s
        Angular stall speed of a record without an angular speed (a held orientation):
        the tool counts as still in rotation below it. With an angular speed, the stall
        speed is ``speed_rad_s * stall_speed_m_s / speed_m_s`` (the translation's share).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    setpoint_torque_cap_share: float = Field(0.5, gt=0.0, le=1.0)
    max_torque_nm: float | None = Field(None, gt=0.0, le=1e3, allow_inf_nan=False)
    hold_stall_rad_s: float = Field(0.02, ge=0.0, le=10.0)


__all__ = ["ControllerOptions", "RotationOptions", "StopReason"]
