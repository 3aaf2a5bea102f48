"""Section IV of the paper, re-measured in the MuJoCo cell: ``python -m bench.paper``.

E1 (Fig. 8) direction error against the number of demonstrations, E2 (Figs. 9a-c) the
number of compliant axes, E3 (Fig. 11) sliding along the side of the groove, E4 (Fig. 12)
reproduction on changed funnels against a stiff controller and a DMP, and the speed of the
simulation. Each experiment module returns an :class:`Outcome` (claims, tables, figures,
notes) that :mod:`bench.paper.report` turns into ``report.md`` and rich tables.

This module holds what the experiments share: the run's sizes (:class:`Settings`), the
per-demonstration variation of the simulated teacher, start points on a funnel, and the
containers of the report.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from services.sim.params import TeacherParams
from services.sim.scene import Scene, envelope_point

FloatArray = npt.NDArray[np.float64]
#: Called once per finished unit of work (a demonstration, a learning, a run).
Advance = Callable[[], None]

#: Seed of every random draw of the run (each experiment derives its own stream).
SEED = 2017
#: Paper Sec. IV: maximum human error angle alpha (degrees).
ALPHA_DEG = 20.0
#: Ground truth of the funnel's desired direction: straight down its axis.
DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class Settings:
    """Sizes of one run; :meth:`full` is the report, :meth:`quick` a smoke test."""

    quick: bool
    e1_sessions: int
    e2_demos: int
    e2_pairs: int
    e3_pairs: int
    e3_set: int
    e4_starts: int
    speed_reps: int
    seed: int = SEED

    @classmethod
    def full(cls) -> Settings:
        return cls(False, 8, 30, 100, 100, 30, 100, 5)

    @classmethod
    def quick_run(cls) -> Settings:
        return cls(True, 1, 10, 20, 8, 8, 6, 1)

    def rng(self, experiment: int, *more: int) -> np.random.Generator:
        """An independent, reproducible random stream for ``experiment`` (and sub-streams)."""
        return np.random.default_rng(np.random.SeedSequence([self.seed, experiment, *more]))


@dataclass(frozen=True)
class Claim:
    """One row of the report's first table."""

    experiment: str
    claim: str
    measured: str
    goal: str
    met: bool | None  # None: a baseline, reported whatever it scores


@dataclass(frozen=True)
class TableData:
    """A table of the report: printed with rich and written as markdown."""

    title: str
    header: Sequence[str]
    rows: Sequence[Sequence[str]]


@dataclass
class Outcome:
    """What one experiment contributes to the report."""

    key: str
    title: str
    claims: list[Claim] = field(default_factory=list)
    tables: list[TableData] = field(default_factory=list)
    figures: list[tuple[Path, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0


def varied_teacher(
    rng: np.random.Generator,
    *,
    deviation_deg: tuple[float, float] = (2.0, 6.0),
    bias_deg: tuple[float, float] = (0.0, 4.0),
    push_n: tuple[float, float] = (5.0, 10.0),
    speed_m_s: tuple[float, float] = (0.04, 0.06),
    max_duration_s: float | None = None,
    goal_radius_m: float = 0.003,
) -> TeacherParams:
    """A teacher as one person on one demonstration: push, speed and errors drawn anew.

    The paper's teachers push with 5-10 N; the deviation (slow wander) and bias (constant
    offset) of the push direction are a few degrees, well inside alpha = 20 degrees. The
    free-space speed of 4-6 cm/s gives 2-3 cm/s sliding on a 45-degree wall (DESIGN: keep
    sliding at 2-5 cm/s).
    """
    return TeacherParams(
        push_n=float(rng.uniform(*push_n)),
        speed_m_s=float(rng.uniform(*speed_m_s)),
        deviation_deg=float(rng.uniform(*deviation_deg)),
        bias_deg=float(rng.uniform(*bias_deg)),
        max_duration_s=max_duration_s,
        goal_radius_m=goal_radius_m,
    )


def surface_start(scene: Scene, x_m: float, y_m: float) -> FloatArray:
    """The tool centre touching a convex, upward-facing scene above ``(x_m, y_m)``."""
    return scene.tool_centre_m(envelope_point(list(scene.plates), x_m, y_m))


def funnel_start(
    scene: Scene, azimuth_deg: float, radius_m: float, centre_m: Sequence[float] = (0.0, 0.0)
) -> FloatArray:
    """The tool centre on a funnel's wall at an azimuth and distance from its axis."""
    azimuth = math.radians(azimuth_deg)
    return surface_start(
        scene,
        centre_m[0] + radius_m * math.cos(azimuth),
        centre_m[1] + radius_m * math.sin(azimuth),
    )


def percentile_text(values: npt.ArrayLike, scale: float = 1.0, digits: int = 2) -> str:
    """``"p25 / median / p75"`` of ``values`` times ``scale``."""
    p25, p50, p75 = np.percentile(np.asarray(values, dtype=np.float64) * scale, [25, 50, 75])
    return f"{p25:.{digits}f} / {p50:.{digits}f} / {p75:.{digits}f}"


def yes_no(flag: bool) -> str:
    return "MET" if flag else "NOT MET"
