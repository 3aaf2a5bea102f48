"""Section IV of the paper, re-measured in the MuJoCo cell: ``python -m bench.paper``.

E1 (Fig. 8) direction error against the number of demonstrations, E2 (Figs. 9a-c) the
number of compliant axes, E3 (Fig. 11) sliding along the side of the groove, E4 (Fig. 12)
reproduction on changed funnels against a stiff controller and a DMP, E5 (issue 14) a
6-D primitive inserting a tilted peg against the 3-D primitive, a stiff controller and a
DMP, and the speed of the simulation. Each experiment module returns an :class:`Outcome`
(claims, tables, figures, notes) that :mod:`bench.paper.report` turns into ``report.md``
and rich tables.

This module holds what the experiments share: the run's sizes (:class:`Settings`), the
teacher and sensor of one demonstration (:func:`demonstration_params`, from a
:class:`~pipeline.synthetic.person.TeachingStyle`), start points on a funnel, and the
containers of the report.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.schemas.arrays import FloatArray
from cprim.services.sim.params import SensorParams, TeacherParams
from cprim.services.sim.scene import Scene, envelope_point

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
    """Sizes of one run; :meth:`full` is the report, :meth:`quick_run` a smoke test.

    ``e2_pool`` demonstrations per scene from which ``e2_sets`` sets of each size are drawn.
    """

    quick: bool
    e1_sessions: int
    e2_pool: int
    e2_sets: int
    e3_pairs: int
    e3_set: int
    e4_starts: int
    speed_reps: int
    e5_starts: int = 50
    seed: int = SEED

    @classmethod
    def full(cls) -> Settings:
        return cls(False, 8, 64, 100, 100, 30, 100, 5, 50)

    @classmethod
    def quick_run(cls) -> Settings:
        return cls(True, 1, 16, 10, 8, 8, 6, 1, 8)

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
    teacher: str = ""  # the teaching style's name; "" when the claim does not depend on it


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
    teacher: str = ""  # as in Claim
    claims: list[Claim] = field(default_factory=list)
    tables: list[TableData] = field(default_factory=list)
    figures: list[tuple[Path, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0


#: What today's cell takes of a draw in :func:`demonstration_params` (for the report).
DRAW_USED = (
    "every part of the draw: the push's direction error and its magnitude's variation, "
    "speed, pauses, tremor, approach and retreat, F/T bias, drift and gravity residual, noise"
)


def demonstration_params(
    style: TeachingStyle,
    rng: np.random.Generator,
    *,
    goal_radius_m: float = 0.003,
    max_duration_s: float | None = None,
) -> tuple[TeacherParams, SensorParams]:
    """The teacher and sensor of one demonstration: ``style`` drawn anew from ``rng``.

    E1-E3 get every teacher here, so that one demonstration differs from the next as one
    person's do (:mod:`pipeline.synthetic.person`); E4 still learns from a fixed teacher.

    Parameters
    ----------
    style
        The teaching style (:data:`~pipeline.synthetic.person.HUMAN`, ``PRECISE``, ...).
    rng
        Source of the draw; the demonstration's own draws follow from the same stream.
    goal_radius_m
        The demonstration ends this close to the scene's goal, metres.
    max_duration_s
        Longest demonstration, seconds; ``None``: the scene's own duration.

    Returns
    -------
    tuple[TeacherParams, SensorParams]
        How the teacher pushes and how the F/T sensor and pose stream read it.
    """
    draw = style.draw(rng)
    teacher = TeacherParams.from_draw(
        draw, goal_radius_m=goal_radius_m, max_duration_s=max_duration_s
    )
    sensor = SensorParams.from_draw(draw)
    return teacher, sensor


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
