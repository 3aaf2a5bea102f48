"""The scenes of the robot cell and their registry :data:`SCENES`.

Every scene is built in its own local frame (z up, metres) and placed in the base frame by
a :class:`~services.sim.plates.Pose`:

========================  ====================================================================
``free``                  free space (no plates); the teacher pushes -z
``groove``                V-groove of two plates at 90 degrees, groove line on the x axis
``groove-inclined``       the groove turned 30 degrees about y: its line descends towards +x
``wall``                  one vertical wall (the plane y = 0, tool on y < 0); the teacher
                          pushes along +x into it, 40 degrees from the wall
``funnel``                straight funnel: 12 plates at 45 degrees, apex at the origin, rim
                          8 cm from the axis
``funnel-curved``         a bowl of 3 rings of 12 plates, 60 degrees at the rim, then 45,
                          then 30 at the bottom (steep to shallow going down)
``funnel-tilted``         the straight funnel tilted 15 degrees about the tangent of its rim
                          at (0.08, 0, 0.08)
``funnel-shifted``        the straight funnel shifted by (0.03, -0.02, 0)
========================  ====================================================================

Funnel and groove scenes push -z; the goal of a funnel is the rest point of the tool's
centre at its bottom, that of a groove the rest line along its bottom. Random starts reach
to the edge of the workpiece, past the teacher's starts (the product's promise: starts the
teacher never showed): 3 cm from a funnel's axis up to its rim at 8 cm (any azimuth; the
teacher starts at 6 cm), 1.5 cm from a groove's line up to the top of either wall at
5.66 cm (the teacher starts at 5 cm), or on the wall's face. Nearer the bottom a run is a
few millimetres long and tells little (a stiff controller often succeeds there too).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from cprim.pipeline.synthetic.sets import WALL_PUSH
from cprim.schemas.arrays import FloatArray
from cprim.services.errors import UnknownSceneError
from cprim.services.sim.plates import Plate, Pose, groove_plates, ring
from cprim.services.sim.scene import (
    Goal,
    GoalKind,
    LocalSampler,
    LocalSpread,
    Scene,
    envelope_point,
)

#: A scene builder: tool radius (metres) -> scene.
SceneBuilder = Callable[[float], Scene]

DOWN = np.array([0.0, 0.0, -1.0])
FUNNEL_SIDES = 12
FUNNEL_RIM_M = 0.08
FUNNEL_SLOPE_DEG = 45.0
#: Distance from the axis of the teacher's default starts, and the random-start band (up to
#: the rim).
FUNNEL_DEMO_RADIUS_M = 0.06
FUNNEL_START_BAND_M = (0.03, FUNNEL_RIM_M)
#: Curved funnel: ring boundaries (distance from the axis) and slopes, bottom ring first.
CURVED_RADII_M = (0.0, 0.025, 0.05, 0.08)
CURVED_SLOPES_DEG = (30.0, 45.0, 60.0)
FUNNEL_TILT_DEG = 15.0
FUNNEL_SHIFT_M = (0.03, -0.02, 0.0)
GROOVE_WALL_DEG = 45.0
GROOVE_SLANT_M = 0.08
GROOVE_LENGTH_M = 0.2
GROOVE_INCLINE_DEG = 30.0
GROOVE_DEMO_Y_M = 0.05
#: Random starts on either wall, from 1.5 cm off the groove's line up to the wall's top.
GROOVE_START_BAND_M = (0.015, GROOVE_SLANT_M * math.cos(math.radians(GROOVE_WALL_DEG)))


def _funnel_sampler(plates: list[Plate], band_m: tuple[float, float]) -> LocalSampler:
    def sample(rng: np.random.Generator) -> FloatArray:
        azimuth = rng.uniform(0.0, 2.0 * math.pi)
        radius = rng.uniform(*band_m)
        return envelope_point(plates, radius * math.cos(azimuth), radius * math.sin(azimuth))

    return sample


def _funnel_spread(plates: list[Plate], radius_m: float) -> LocalSpread:
    def spread(index: int) -> FloatArray:
        # Perpendicular sides first (0, 90, 180, 270 degrees), then between them.
        azimuth = math.radians(90.0 * index + 22.5 * (index // 4))
        return envelope_point(plates, radius_m * math.cos(azimuth), radius_m * math.sin(azimuth))

    return spread


def _funnel(
    name: str,
    *,
    description: str,
    tool_radius_m: float,
    plates_local: list[Plate],
    bottom_slope_deg: float,
    pose: Pose,
) -> Scene:
    rest_local = np.array([0.0, 0.0, tool_radius_m / math.cos(math.radians(bottom_slope_deg))])
    return Scene(
        name=name,
        description=description,
        tool_radius_m=tool_radius_m,
        plates=tuple(plate.placed(pose) for plate in plates_local),
        goal=Goal(GoalKind.POINT, pose.point(rest_local), np.zeros(3)),
        push_direction=DOWN.copy(),
        duration_s=10.0,
        pose=pose,
        sample_local=_funnel_sampler(plates_local, FUNNEL_START_BAND_M),
        spread_local=_funnel_spread(plates_local, FUNNEL_DEMO_RADIUS_M),
    )


def _straight_funnel_plates() -> list[Plate]:
    return ring(
        sides=FUNNEL_SIDES,
        slope_rad=math.radians(FUNNEL_SLOPE_DEG),
        inner_radius_m=0.0,
        outer_radius_m=FUNNEL_RIM_M,
        inner_height_m=0.0,
    )


def funnel(tool_radius_m: float) -> Scene:
    """Straight funnel: 12 plates at 45 degrees, apex at the origin."""
    return _funnel(
        "funnel",
        description="straight funnel, 12 plates at 45 deg, apex at the origin",
        tool_radius_m=tool_radius_m,
        plates_local=_straight_funnel_plates(),
        bottom_slope_deg=FUNNEL_SLOPE_DEG,
        pose=Pose.identity(),
    )


def funnel_curved(tool_radius_m: float) -> Scene:
    """Bowl-shaped funnel: rings at 30, 45 and 60 degrees from the bottom up."""
    plates: list[Plate] = []
    height = 0.0
    for (inner, outer), slope_deg in zip(
        itertools.pairwise(CURVED_RADII_M), CURVED_SLOPES_DEG, strict=True
    ):
        slope = math.radians(slope_deg)
        plates += ring(
            sides=FUNNEL_SIDES,
            slope_rad=slope,
            inner_radius_m=inner,
            outer_radius_m=outer,
            inner_height_m=height,
        )
        height += (outer - inner) * math.tan(slope)
    return _funnel(
        "funnel-curved",
        description="curved funnel, 3 rings of 12 plates: 60, 45, 30 deg from the rim down",
        tool_radius_m=tool_radius_m,
        plates_local=plates,
        bottom_slope_deg=CURVED_SLOPES_DEG[0],
        pose=Pose.identity(),
    )


def funnel_tilted(tool_radius_m: float) -> Scene:
    """The straight funnel tilted 15 degrees about the tangent of its rim at +x."""
    rim_point = (FUNNEL_RIM_M, 0.0, FUNNEL_RIM_M * math.tan(math.radians(FUNNEL_SLOPE_DEG)))
    pose = Pose.about_point((0.0, 1.0, 0.0), math.radians(FUNNEL_TILT_DEG), rim_point)
    return _funnel(
        "funnel-tilted",
        description="straight funnel tilted 15 deg about its rim at (0.08, 0, 0.08)",
        tool_radius_m=tool_radius_m,
        plates_local=_straight_funnel_plates(),
        bottom_slope_deg=FUNNEL_SLOPE_DEG,
        pose=pose,
    )


def funnel_shifted(tool_radius_m: float) -> Scene:
    """The straight funnel shifted by (0.03, -0.02, 0) m."""
    return _funnel(
        "funnel-shifted",
        description="straight funnel shifted by (0.03, -0.02, 0) m",
        tool_radius_m=tool_radius_m,
        plates_local=_straight_funnel_plates(),
        bottom_slope_deg=FUNNEL_SLOPE_DEG,
        pose=Pose.shift(FUNNEL_SHIFT_M),
    )


def _groove(name: str, description: str, tool_radius_m: float, pose: Pose, x_m: float) -> Scene:
    plates = groove_plates(
        wall_deg=GROOVE_WALL_DEG, slant_m=GROOVE_SLANT_M, length_m=GROOVE_LENGTH_M
    )
    rest = np.array([0.0, 0.0, tool_radius_m / math.cos(math.radians(GROOVE_WALL_DEG))])

    def sample(rng: np.random.Generator) -> FloatArray:
        y = rng.choice([-1.0, 1.0]) * rng.uniform(*GROOVE_START_BAND_M)
        return envelope_point(plates, x_m + rng.uniform(-0.02, 0.02), y)

    def spread(index: int) -> FloatArray:
        side = 1.0 if index % 2 == 0 else -1.0  # both walls, then again a little further on
        return envelope_point(plates, x_m + 0.01 * (index // 2), side * GROOVE_DEMO_Y_M)

    return Scene(
        name=name,
        description=description,
        tool_radius_m=tool_radius_m,
        plates=tuple(plate.placed(pose) for plate in plates),
        goal=Goal(GoalKind.LINE, pose.point(rest), pose.vector((1.0, 0.0, 0.0))),
        push_direction=DOWN.copy(),
        duration_s=10.0,
        pose=pose,
        sample_local=sample,
        spread_local=spread,
    )


def groove(tool_radius_m: float) -> Scene:
    """V-groove of two plates at 90 degrees, groove line along x at z = 0."""
    return _groove(
        "groove", "V-groove, walls at 90 deg, line along x", tool_radius_m, Pose.identity(), 0.0
    )


def groove_inclined(tool_radius_m: float) -> Scene:
    """The groove inclined 30 degrees: its line descends towards +x."""
    pose = Pose.about_point((0.0, 1.0, 0.0), math.radians(GROOVE_INCLINE_DEG), (0.0, 0.0, 0.0))
    return _groove(
        "groove-inclined",
        "V-groove inclined 30 deg, line descending towards +x",
        tool_radius_m,
        pose,
        -0.04,
    )


def wall(tool_radius_m: float) -> Scene:
    """A vertical wall, the plane y = 0, tool on the y < 0 side."""
    plate = Plate(np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), 0.1, 0.1)

    def sample(rng: np.random.Generator) -> FloatArray:
        return np.array([rng.uniform(-0.07, -0.03), 0.0, rng.uniform(-0.05, 0.05)])

    def spread(index: int) -> FloatArray:
        return np.array([-0.06, 0.0, 0.02 * (index % 3 - 1)])

    return Scene(
        name="wall",
        description="vertical wall y = 0; the teacher pushes along +x into it",
        tool_radius_m=tool_radius_m,
        plates=(plate,),
        goal=Goal.none(),
        push_direction=np.asarray(WALL_PUSH, dtype=np.float64).copy(),
        duration_s=3.0,
        pose=Pose.identity(),
        sample_local=sample,
        spread_local=spread,
    )


def free(tool_radius_m: float) -> Scene:
    """Free space: no plates; the teacher pushes -z."""

    def sample(rng: np.random.Generator) -> FloatArray:
        return rng.uniform(-0.05, 0.05, size=3)

    def spread(index: int) -> FloatArray:
        return np.array([0.02 * index, 0.0, 0.0])

    return Scene(
        name="free",
        description="free space, no contact",
        tool_radius_m=tool_radius_m,
        plates=(),
        goal=Goal.none(),
        push_direction=DOWN.copy(),
        duration_s=3.0,
        pose=Pose.identity(),
        sample_local=sample,
        spread_local=spread,
    )


#: Every scene of the cell, by name.
SCENES: dict[str, SceneBuilder] = {
    "free": free,
    "groove": groove,
    "groove-inclined": groove_inclined,
    "wall": wall,
    "funnel": funnel,
    "funnel-curved": funnel_curved,
    "funnel-tilted": funnel_tilted,
    "funnel-shifted": funnel_shifted,
}


def build_scene(name: str, tool_radius_m: float = 0.005) -> Scene:
    """Build the scene called ``name`` for a tool of ``tool_radius_m``.

    Raises
    ------
    UnknownSceneError
        If no scene has that name; the message lists the known ones.
    """
    builder = SCENES.get(name)
    if builder is None:
        raise UnknownSceneError(f"unknown scene {name!r}; known scenes: {', '.join(SCENES)}")
    return builder(tool_radius_m)
