"""Parameters of the learning method; defaults are the paper's values."""

from __future__ import annotations

from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field, field_validator

#: Window lengths ``cprim learn`` repeats the learning at, seconds: the paper's 0.2 s, half
#: of it, and up to ``max_window_s``.
STABILITY_WINDOWS_S = (0.1, 0.2, 0.5, 1.0)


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

    ``max_window_s`` = 1 s: a window that moves less than ``min_displacement_m`` grows
    (consecutive windows merged) up to this length, so a slow but steady demonstration
    keeps its motion down to 1 mm/s, the slow end of hand-held teaching (the real recordings
    of this project move at 1-2 mm/s in places). A pause, where the teacher holds the tool
    still to regrip or to look, lasts seconds, much longer than 1 s, and the tool drifts far
    less than 1 mm meanwhile: it still gives no window. It is also the longest window of
    ``stability_windows_s``; a ``window_s`` above it is used unmerged.

    ``stability_windows_s``: the learning is repeated at these window lengths and the record
    says whether the axis count and the direction hold (``pipeline/stability.py``). Each
    length re-runs the whole chain: three more runs for :data:`STABILITY_WINDOWS_S`,
    measured 2.6x the learning time for 2 human-teacher funnel demonstrations (116 -> 308
    ms) and 3.6x for 8 (226 -> 823 ms), on the loaded 2-core machine. That is small against
    an API job, whose learning figure alone took 5.6-6.0 s there, so ``cprim learn`` and
    every job of ``POST /primitives`` (the worker's only source of jobs) check
    :data:`STABILITY_WINDOWS_S` unless the request names the field. It stays empty (not
    checked) by default here, for the callers that learn thousands of sets (``bench.paper``
    E1-E3) and the learning-speed goals of ``bench/learn_speed.py``. As text, a
    comma-separated list.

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
    max_window_s: float = Field(
        1.0, gt=0.0, le=60.0, description="a window moving too little grows up to this, seconds"
    )
    polygon: PolygonMode = PolygonMode.ARCS
    edge_samples: int = Field(8, ge=2, le=64, description="points per great-circle edge")
    ring_points: int = Field(32, ge=8, le=256, description="points of a free-space polygon")
    parallel_deg: float = Field(
        1.0, ge=0.0, lt=45.0, description="force and motion closer than this count as parallel"
    )
    min_inlier_fraction: float = Field(
        0.5, ge=0.0, lt=1.0, description="the consensus must hold more than this share of windows"
    )
    stability_windows_s: tuple[float, ...] = Field(
        (),
        max_length=8,
        description="window lengths the learning is repeated at, seconds (empty: none)",
    )

    @field_validator("stability_windows_s", mode="before")
    @classmethod
    def _split_list(cls, value: object) -> object:
        if isinstance(value, str):
            return tuple(item.strip() for item in value.split(",") if item.strip())
        return value

    @field_validator("stability_windows_s")
    @classmethod
    def _check_windows(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        for window_s in value:
            if not 0.0 < window_s <= 10.0:
                raise ValueError(f"window length {window_s} s is not in (0, 10]")
        return value

    @property
    def force_residual_n(self) -> float:
        """A compensated wrist sensor's typical residual, newtons: a quarter of the threshold.

        The class docstring puts the residual at 0.5-1 N against the 2 N threshold. The
        passivity check allows its typical size (0.5 N, the low end; the simulated person's
        bias, drift and residual add to 0.62 N): a force component along the motion this
        small is not held against the force. The compliant-axis decision allows its bound,
        twice this (the high end), for how far it can turn the normal force's line.
        """
        return 0.25 * self.contact_force_n
