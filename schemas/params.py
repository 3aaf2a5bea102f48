"""Parameters of the learning method; defaults are the paper's values."""

from __future__ import annotations

from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field


class PolygonMode(StrEnum):
    """How a window's constraint region is turned into a polygon in angular coordinates."""

    ARCS = "arcs"
    """Sample points along the great-circle edges of the spherical quadrilateral."""
    CORNERS = "corners"
    """The paper's polygon: the four projected corners only."""


class LearningParams(BaseModel):
    """Learning parameters (paper, Sec. III-IV, unless noted).

    The contact-force threshold and the minimum displacement are not given in the paper;
    the values below are this project's choice, justified here.

    ``contact_force_n`` = 2 N: a window whose mean force is below it is free space. It sits
    above the residual of a gravity-compensated wrist F/T sensor (about 0.5-1 N for a tool of
    1-2 kg with a calibration error of a few percent) and below the lightest contact force a
    teacher uses for sliding (the paper's funnel and valley, and the peg and contour
    recordings of this project, show 2-25 N). Near the threshold ``F/|F|`` is dominated by the
    residual, which is why the paper calls the normalisation volatile.

    ``min_displacement_m`` = 1 mm per window: a window that moves less gives no direction.
    Kinematic and tracker position noise is about 0.05-0.1 mm, so a 1 mm displacement still
    has a direction error of at most ~6 degrees, well inside alpha = 20 degrees, while a
    teacher moving at 2-5 cm/s covers 4-10 mm in a 0.2 s window.

    **Bounds on the work.** The vote grid covers the polygons' extent in angular
    coordinates, at most 180 x 180 degrees, so ``grid_deg`` >= 0.1 bounds it at
    1800 x 1800 = 3.24 million cells, the largest grid a job may build (the paper's 1 degree:
    at most 32,400). Counting, the consensus mask and its vector median (an FFT convolution
    over the consensus box with a kernel of twice its size) take about 160 bytes per cell
    (measured: two funnel sides at 0.1 degrees, 0.70 million cells, 113 MB more at peak),
    so at most about 0.55 GB; at 0.02 degrees it was 2.9 GB, at 0.01 over 8 GB. The polygons
    hold at most ``4 * edge_samples`` (256) or ``ring_points`` (256) vertices per window.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    alpha_deg: float = Field(20.0, gt=0.0, lt=60.0, description="maximum human error angle alpha")
    sigma_rad2: float = Field(0.03, gt=0.0, le=1.0, description="variance of the human error")
    window_s: float = Field(0.2, gt=0.0, le=10.0, description="window length, seconds")
    grid_deg: float = Field(
        1.0,
        ge=0.1,
        le=10.0,
        description="vote grid cell size, degrees (>= 0.1: at most 3.24M cells)",
    )
    contact_force_n: float = Field(2.0, ge=0.0, le=1000.0, description="free-space threshold")
    min_displacement_m: float = Field(0.001, ge=0.0, le=1.0, description="per window")
    polygon: PolygonMode = PolygonMode.ARCS
    edge_samples: int = Field(8, ge=2, le=64, description="points per great-circle edge")
    ring_points: int = Field(32, ge=8, le=256, description="points of a free-space polygon")
    parallel_deg: float = Field(
        1.0, ge=0.0, lt=45.0, description="force and motion closer than this count as parallel"
    )
    min_inlier_fraction: float = Field(
        0.5, ge=0.0, lt=1.0, description="the consensus must hold more than this share of windows"
    )
