"""The primitive record: what is learned, how to execute it, the evidence and provenance."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator, model_validator

from cprim.schemas.arrays import ORTHOGONAL_TOLERANCE, check_unit_vector
from cprim.schemas.params import LearningParams

SCHEMA_VERSION = "1"

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vector3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
Point2 = tuple[FiniteFloat, FiniteFloat]


def _unit(value: Vector3) -> Vector3:
    x, y, z = check_unit_vector(value).tolist()
    return (x, y, z)


UnitVector3 = Annotated[Vector3, AfterValidator(_unit)]


def check_axes(
    direction: Vector3 | None, axes: Sequence[Vector3], name: str = "compliant_axes"
) -> None:
    """Check that ``axes`` are orthonormal and orthogonal to ``direction`` (if any).

    Raises
    ------
    ValueError
        Naming the axis and the dot product that is off by more than ``ORTHOGONAL_TOLERANCE``.
    """
    vectors = [np.asarray(axis) for axis in axes]
    if direction is not None:
        for index, axis in enumerate(vectors):
            dot = float(axis @ np.asarray(direction))
            if abs(dot) > ORTHOGONAL_TOLERANCE:
                raise ValueError(f"{name}[{index}] is not orthogonal to direction (dot {dot:.3g})")
    for i, first in enumerate(vectors):
        for second in vectors[i + 1 :]:
            dot = float(first @ second)
            if abs(dot) > ORTHOGONAL_TOLERANCE:
                raise ValueError(f"{name} are not orthogonal to each other (dot {dot:.3g})")


class ExecutionParams(BaseModel):
    """How the impedance executor runs the primitive (docs/algorithm.md#reproduction)."""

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


class CutSpan(BaseModel):
    """A time span of a demonstration left out of the learning, and why."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    start_ns: int
    end_ns: int
    reason: str = Field(
        min_length=1,
        description="lead_in, lead_out, release, reverse or eased (pipeline.phases)",
    )


class DemonstrationEvidence(BaseModel):
    """Per-demonstration evidence.

    ``used_start_ns``/``used_end_ns`` and ``cut`` say which span of the recording was the
    primitive and what was left out; ``n_positive_work`` counts the contact windows in which
    the force did clearly positive work on the tool (pipeline.sanity). Records written
    before these fields existed read back with their defaults.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: str
    n_windows: int = Field(ge=0, description="windows that moved enough to give a constraint")
    n_dropped: int = Field(
        ge=0, description="base windows dropped: not moving min_displacement_m within max_window_s"
    )
    n_free_space: int = Field(ge=0, description="constraint windows without contact force")
    n_inliers: int = Field(ge=0)
    mean_direction: UnitVector3 = Field(description="mean motion direction, base frame")
    phi_rad: Point2 = Field(description="mean direction in the compliance plane (Alg. 4)")
    contact_deflection_rad: Point2 | None = Field(
        None,
        description="the part of the deflection the contact force explains: the point the "
        "axis models are fitted to (pipeline.compliance)",
    )
    used_for_axes: bool = Field(description="counted in the choice of compliant axes")
    travel_m: FiniteFloat = Field(ge=0.0)
    used_start_ns: int | None = Field(None, description="start of the span learned from")
    used_end_ns: int | None = Field(None, description="end of the span learned from")
    cut: list[CutSpan] = Field(default_factory=list, description="spans left out")
    n_positive_work: int = Field(0, ge=0, description="contact windows doing positive work")


class StabilityRun(BaseModel):
    """The learning repeated at one window length: what it gave, or why it failed."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    window_s: FiniteFloat = Field(gt=0.0, description="window length, seconds")
    direction: UnitVector3 | None = Field(None, description="learned direction, base frame")
    n_compliant_axes: int | None = Field(None, ge=0, le=2)
    n_windows: int | None = Field(None, ge=0)
    error: str | None = Field(None, description="why nothing was learned at this length")


class WindowStability(BaseModel):
    """How the learning depends on ``window_s`` (``pipeline/stability.py``)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    runs: list[StabilityRun] = Field(description="one per window length, shortest first")
    max_angle_deg: FiniteFloat = Field(
        ge=0.0, description="largest angle between two learned directions, degrees"
    )
    axis_counts_agree: bool = Field(description="every run learned the same number of axes")
    stable: bool = Field(description="counts agree and directions within alpha / 2")


class Evidence(BaseModel):
    """What the learned primitive rests on (docs/contracts.md#the-primitive-record)."""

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
    direction_rad: Point2 | None = Field(
        None,
        description="the chosen direction in Phi, angular coordinates of the projection frame "
        "(least squares to every window's evidence, pipeline.agreement); older records: the "
        "Chebyshev centre",
    )
    margin_rad: FiniteFloat = Field(ge=0.0, description="Chebyshev radius of Phi")
    bic: tuple[FiniteFloat, FiniteFloat, FiniteFloat] = Field(description="models 0, 1, 2 axes")
    bic_parameters: tuple[int, int, int] = Field(description="k of each model in BIC")
    log_likelihood: tuple[FiniteFloat, FiniteFloat, FiniteFloat]
    demonstrations: list[DemonstrationEvidence]
    warnings: list[LearningWarning] = Field(default_factory=list)
    window_stability: WindowStability | None = Field(
        None, description="the learning repeated at other window lengths (absent: not checked)"
    )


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
        check_axes(self.direction, self.compliant_axes)
        return self

    @property
    def n_compliant_axes(self) -> int:
        """Number of compliant axes (0, 1 or 2)."""
        return len(self.compliant_axes)
