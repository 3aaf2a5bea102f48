"""The rotational part of a version-2 primitive record, and the parameters that learn it.

docs/contracts.md#the-rotational-part and docs/algorithm.md#the-rotation. Every vector is in
the record's base frame except ``reference_point_m``, which is in the tool frame (the frame
of the demonstrations' poses): it is a point fixed on the tool.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from cprim.schemas.primitive import (
    FiniteFloat,
    LearningWarning,
    UnitVector3,
    Vector3,
    check_axes,
)

#: How far from the tool origin a centre of compliance may be, metres, per coordinate: a
#: point on a tool a robot holds is within its reach (1-3 m); 10 m is generous, and farther
#: the torque it refers to (``tau - (R p) x f``) is a lever no tool has.
MAX_REFERENCE_OFFSET_M = 10.0
ReferenceCoordinate = Annotated[
    float, Field(ge=-MAX_REFERENCE_OFFSET_M, le=MAX_REFERENCE_OFFSET_M, allow_inf_nan=False)
]
#: A centre of compliance as a request gives it: tool frame, metres, within the bound.
ReferencePoint = tuple[ReferenceCoordinate, ReferenceCoordinate, ReferenceCoordinate]


class RotationParams(BaseModel):
    """Thresholds of the rotational chain (the paper is 3-D: each value is this project's).

    The shared ones (alpha, windows, grid) are in :class:`schemas.LearningParams`.

    ``contact_torque_nm`` = 0.05 N m: a window whose mean torque about the reference point
    is below it is free space. It is the torque of the force threshold (``contact_force_n``,
    2 N) at 25 mm from the reference point, the radius of a hand-held peg or tool tip; a
    compensated sensor's residual (0.5 N, ``force_residual_n``) at that lever is 0.0125 N m,
    a quarter of it, as for forces; ``torque_residual_nm`` = 0.025 N m, half the
    threshold, is the bound on how far the residual turns a torque's direction (the
    translational chain's 1 N against 2 N).

    ``min_rotation_deg`` = 1 degree per window: a window that turns less gives no rotation
    axis. Tracker and kinematic orientation noise is 0.05-0.1 degrees, so a 1 degree turn
    has an axis error of at most about 6 degrees, as a 1 mm displacement does for a
    direction. A window turning less grows up to ``max_window_s``, as the translational ones.

    ``sigma_rad2`` = 0.03 rad^2: the teacher's error of the rotation axis, the paper's value
    for the direction.

    ``hold_sigma_rad2`` = 0.0076 rad^2 (5 degrees): how far a person holding a tool's
    orientation lets it drift over a demonstration; the variance of the contact-caused
    rotation when there is no desired rotation.

    ``min_total_rotation_deg`` = 5 degrees: a demonstration whose first and last
    orientation (of the span learned from) are closer did not rotate: it is the hold
    error, not a motion.

    ``driven_share`` = 0.5: the rotation is the teacher's (a desired angular direction) when
    more than this share of the turning (in angle) is in windows the contact cannot
    explain: free space, or a torque not along the turn.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    contact_torque_nm: FiniteFloat = Field(0.05, ge=0.0, le=100.0, description="free space below")
    torque_residual_nm: FiniteFloat = Field(
        0.025, ge=0.0, le=100.0, description="torque the sensor may be off by, N m"
    )
    min_rotation_deg: FiniteFloat = Field(1.0, gt=0.0, le=90.0, description="per window")
    sigma_rad2: FiniteFloat = Field(0.03, gt=0.0, le=1.0, description="error of the axis")
    hold_sigma_rad2: FiniteFloat = Field(
        0.0076, gt=0.0, le=1.0, description="orientation drift of a held tool, rad^2"
    )
    min_total_rotation_deg: FiniteFloat = Field(5.0, ge=0.0, le=180.0)
    driven_share: FiniteFloat = Field(0.5, ge=0.0, lt=1.0)


class RotationalExecution(BaseModel):
    """How a 6-D impedance executor runs the rotational part (gains about the reference point)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    stiffness_nm_rad: FiniteFloat = Field(10.0, gt=0.0, description="stiff rotational axes")
    compliant_stiffness_nm_rad: FiniteFloat = Field(0.0, ge=0.0, description="compliant axes")
    damping_nms_rad: FiniteFloat = Field(
        0.2, ge=0.0, description="every rotational axis, N m s/rad (a compliant one too)"
    )
    speed_rad_s: FiniteFloat = Field(
        0.2, ge=0.0, le=20.0, description="set-point angular speed along the direction"
    )
    travel_rad: FiniteFloat = Field(
        0.0, ge=0.0, le=6.3, description="longest demonstrated turn along the direction"
    )
    torque_limit_nm: FiniteFloat = Field(2.0, gt=0.0, description="stop above this torque")


class RotationalDemonstrationEvidence(BaseModel):
    """What one demonstration shows of the rotation."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: str
    n_windows: int = Field(ge=0, description="windows turning at least min_rotation_deg")
    n_free_space: int = Field(ge=0, description="of them, below contact_torque_nm")
    n_contact_driven: int = Field(ge=0, description="of them, turning along the contact torque")
    n_inliers: int = Field(ge=0, description="of them, admitting the angular direction")
    rotation_deg: FiniteFloat = Field(ge=0.0, description="first to last orientation, degrees")
    mean_axis: UnitVector3 | None = Field(None, description="unit sum of the windows' axes")
    contact_rotation_rad: Vector3 = Field(
        description="the rotation the contact explains (rotation vector, base frame): the "
        "point the axis models are fitted to"
    )
    used_for_axes: bool


class RotationalEvidence(BaseModel):
    """What the rotational part rests on (docs/contracts.md#the-rotational-part)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    n_windows: int = Field(ge=0)
    n_inliers: int = Field(ge=0)
    driven_share: FiniteFloat = Field(
        ge=0.0, le=1.0, description="share of the turn the contact cannot explain"
    )
    projection_from_base: tuple[Vector3, Vector3, Vector3] | None = None
    feasible_region_rad: list[tuple[FiniteFloat, FiniteFloat]] = Field(default_factory=list)
    chebyshev_center_rad: tuple[FiniteFloat, FiniteFloat] | None = None
    direction_rad: tuple[FiniteFloat, FiniteFloat] | None = None
    margin_rad: FiniteFloat | None = Field(None, ge=0.0)
    bic: list[FiniteFloat] = Field(description="models with 0, 1, ... axes")
    bic_parameters: list[int] = Field(description="k of each model in BIC")
    log_likelihood: list[FiniteFloat]
    demonstrations: list[RotationalDemonstrationEvidence]
    warnings: list[LearningWarning] = Field(default_factory=list)
    params: RotationParams = Field(default_factory=RotationParams)


class RotationalPart(BaseModel):
    """A desired angular direction (or none) and 0-3 rotational compliant axes.

    With a direction, 0-2 axes orthogonal to it; without one (the orientation is held), 0-3
    orthonormal axes. Angular vectors are rotation axes (right hand), base frame; the
    wrench and the gains are about ``reference_point_m``, the centre of compliance.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    reference_point_m: Vector3 = Field(description="centre of compliance, tool frame, metres")
    direction: UnitVector3 | None = Field(description="desired angular direction, or none: hold")
    compliant_axes: list[UnitVector3] = Field(max_length=3)
    execution: RotationalExecution = Field(default_factory=RotationalExecution)
    evidence: RotationalEvidence | None = None

    @model_validator(mode="after")
    def _check_axes(self) -> RotationalPart:
        if self.direction is not None and len(self.compliant_axes) > 2:
            raise ValueError(
                "rotation.compliant_axes: at most 2 beside a direction, "
                f"got {len(self.compliant_axes)}"
            )
        check_axes(self.direction, self.compliant_axes, "rotation.compliant_axes")
        return self

    @property
    def n_compliant_axes(self) -> int:
        """Number of rotational compliant axes (0-3)."""
        return len(self.compliant_axes)
