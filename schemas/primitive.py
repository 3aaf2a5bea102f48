"""The primitive record: what is learned, how to execute it, the evidence and provenance."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator, model_validator

from schemas.arrays import ORTHOGONAL_TOLERANCE, check_unit_vector
from schemas.params import LearningParams

SCHEMA_VERSION = "1"

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vector3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
Point2 = tuple[FiniteFloat, FiniteFloat]


def _unit(value: Vector3) -> Vector3:
    x, y, z = check_unit_vector(value).tolist()
    return (x, y, z)


UnitVector3 = Annotated[Vector3, AfterValidator(_unit)]


class ExecutionParams(BaseModel):
    """How the impedance executor runs the primitive (DESIGN step 7)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    stiffness_n_m: FiniteFloat = Field(500.0, gt=0.0, description="stiff axes")
    compliant_stiffness_n_m: FiniteFloat = Field(0.0, ge=0.0, description="compliant axes")
    damping_ratio: FiniteFloat = Field(0.7, gt=0.0, le=10.0)
    speed_m_s: FiniteFloat = Field(0.03, gt=0.0, le=2.0, description="set-point speed")
    travel_m: FiniteFloat = Field(0.1, gt=0.0, le=10.0, description="longest demonstrated travel")
    travel_margin: FiniteFloat = Field(0.25, ge=0.0, le=10.0, description="share added to travel")
    contact_travel_margin: FiniteFloat = Field(
        1.0,
        ge=0.0,
        le=10.0,
        description="share added to travel while the run progresses under contact (hard cap)",
    )
    stall_speed_m_s: FiniteFloat = Field(0.003, ge=0.0, description="slower than this is a stall")
    stall_time_s: FiniteFloat = Field(1.0, gt=0.0, description="for this long")
    force_limit_n: FiniteFloat = Field(40.0, gt=0.0, description="stop above this force")
    time_limit_s: FiniteFloat = Field(30.0, gt=0.0)


class LearningWarning(BaseModel):
    """Something a person should know about this learning, and what to do about it."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    code: str = Field(min_length=1)
    message: str = Field(min_length=1)


class DemonstrationEvidence(BaseModel):
    """Per-demonstration evidence."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: str
    n_windows: int = Field(ge=0, description="windows that moved enough to give a constraint")
    n_dropped: int = Field(ge=0, description="windows dropped for moving too little")
    n_free_space: int = Field(ge=0, description="constraint windows without contact force")
    n_inliers: int = Field(ge=0)
    mean_direction: UnitVector3 = Field(description="mean motion direction, base frame")
    phi_rad: Point2 = Field(description="mean direction in the compliance plane (Alg. 4)")
    used_for_axes: bool = Field(description="counted in the choice of compliant axes")
    travel_m: FiniteFloat = Field(ge=0.0)


class Evidence(BaseModel):
    """What the learned primitive rests on (DESIGN "Primitive record")."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    n_demonstrations: int = Field(ge=1)
    n_windows: int = Field(ge=1)
    n_inliers: int = Field(ge=1)
    projection_center: UnitVector3 = Field(description="direction mapped to theta = 0")
    projection_from_base: tuple[Vector3, Vector3, Vector3] = Field(
        description="rotation (rows) taking base-frame vectors to the projection frame"
    )
    feasible_region_rad: list[Point2] = Field(description="Phi, angular coordinates, radians")
    chebyshev_center_rad: Point2
    margin_rad: FiniteFloat = Field(ge=0.0, description="Chebyshev radius of Phi")
    bic: tuple[FiniteFloat, FiniteFloat, FiniteFloat] = Field(description="models 0, 1, 2 axes")
    bic_parameters: tuple[int, int, int] = Field(description="k of each model in BIC")
    log_likelihood: tuple[FiniteFloat, FiniteFloat, FiniteFloat]
    demonstrations: list[DemonstrationEvidence]
    warnings: list[LearningWarning] = Field(default_factory=list)


class SourceRange(BaseModel):
    """One input of the learning: a file or log and the time range used."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: str
    start_ns: int
    end_ns: int


class Provenance(BaseModel):
    """Where a record came from, enough to learn it again."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    sources: list[SourceRange]
    params: LearningParams
    package_version: str


class PrimitiveRecord(BaseModel):
    """A compliant motion primitive: a desired direction and 0, 1 or 2 compliant axes.

    ``direction`` and ``compliant_axes`` are unit vectors in ``frame_id``; the axes are
    orthonormal and orthogonal to the direction (within ``ORTHOGONAL_TOLERANCE``).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    schema_version: str = SCHEMA_VERSION
    frame_id: str = Field(min_length=1)
    direction: UnitVector3
    compliant_axes: list[UnitVector3] = Field(max_length=2)
    execution: ExecutionParams = Field(default_factory=ExecutionParams)
    evidence: Evidence | None = None
    provenance: Provenance | None = None

    @field_validator("schema_version")
    @classmethod
    def _known_version(cls, value: str) -> str:
        if value != SCHEMA_VERSION:
            raise ValueError(f"unknown schema_version {value!r}, expected {SCHEMA_VERSION!r}")
        return value

    @model_validator(mode="after")
    def _check_axes(self) -> PrimitiveRecord:
        direction = np.asarray(self.direction)
        axes = [np.asarray(axis) for axis in self.compliant_axes]
        for index, axis in enumerate(axes):
            dot = float(axis @ direction)
            if abs(dot) > ORTHOGONAL_TOLERANCE:
                raise ValueError(
                    f"compliant_axes[{index}] is not orthogonal to direction (dot {dot:.3g})"
                )
        if len(axes) == 2:
            dot = float(axes[0] @ axes[1])
            if abs(dot) > ORTHOGONAL_TOLERANCE:
                raise ValueError(f"compliant_axes are not orthogonal to each other (dot {dot:.3g})")
        return self

    @property
    def n_compliant_axes(self) -> int:
        """Number of compliant axes (0, 1 or 2)."""
        return len(self.compliant_axes)
