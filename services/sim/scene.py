"""A scene of the robot cell: plates, a goal, and where the tool can start.

A :class:`Scene` knows its plates in the base frame (for the MJCF), the :class:`Goal` of the
tool's centre (the funnel's bottom, the groove's line; none in free space or at a wall),
the direction the simulated teacher pushes in, and how to place the tool on its surfaces:
:meth:`Scene.tool_centre_m` turns a chosen surface point into the tool centre touching it
(rejecting points off the surfaces), :meth:`Scene.random_starts_m` draws random ones and
:meth:`Scene.demonstration_starts_m` gives the teacher's default, spread-out starts.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import StartOffSurfaceError
from cprim.services.sim.plates import Plate, Pose

#: A chosen start point is on a surface when it is this close to a plate's top face, metres.
ON_SURFACE_TOLERANCE_M = 0.001
#: Faces whose planes are this close to a point, relative to the nearest, are tied: the
#: point lies where they meet, and rounding alone orders them, metres.
TIE_M = 1e-9
#: Projection sweeps that move a tool centre out of every plate it would penetrate.
_PROJECTION_SWEEPS = 50


class GoalKind(StrEnum):
    """What the tool's centre should reach."""

    POINT = "point"
    """The rest point at the bottom of a funnel."""
    LINE = "line"
    """The rest line along the bottom of a groove."""
    NONE = "none"
    """Free space and a wall have no goal."""


@dataclass(frozen=True)
class Goal:
    """Where the tool's centre rests when the motion is done, base frame.

    For a funnel the point where the sphere touches the walls at the bottom; for a groove
    the line along which it touches both walls. These are rigid-contact positions: pushed
    with 10 N, MuJoCo's soft contact (default ``solref``) sinks the tool about 0.15 mm
    further in a funnel (the push spread over many walls) and 0.7 mm in the groove.

    Attributes
    ----------
    kind
        Point, line or none.
    point_m
        Shape (3,): the rest point, or a point of the rest line, metres.
    direction
        Shape (3,): unit direction of the rest line (zeros for a point or no goal).
    """

    kind: GoalKind
    point_m: FloatArray
    direction: FloatArray

    @classmethod
    def none(cls) -> Goal:
        """No goal."""
        return cls(GoalKind.NONE, np.zeros(3), np.zeros(3))

    def distance_m(self, position_m: npt.ArrayLike) -> float:
        """Distance of a tool centre to the goal, metres (``nan`` without a goal)."""
        offset = np.asarray(position_m, dtype=np.float64) - self.point_m
        if self.kind is GoalKind.NONE:
            return math.nan
        if self.kind is GoalKind.LINE:
            offset = offset - (offset @ self.direction) * self.direction
        return float(np.linalg.norm(offset))


#: A surface point, local frame, from a random generator (random starts).
LocalSampler = Callable[[np.random.Generator], FloatArray]
#: The i-th default demonstration start, a surface point, local frame.
LocalSpread = Callable[[int], FloatArray]


@dataclass(frozen=True)
class Scene:
    """A scene of the cell (base frame, metres); see the module docstring.

    Attributes
    ----------
    name, description
        Registry name and a line for people.
    tool_radius_m
        Radius of the tool the goal and the starts are computed for.
    plates
        The plates, base frame.
    goal
        Where the tool's centre should end.
    push_direction
        Shape (3,): unit direction the simulated teacher pushes in.
    duration_s
        Longest demonstration the teacher gives in this scene, seconds.
    pose
        The scene's local frame in the base frame (tilt, shift).
    sample_local
        Draws a random start surface point in the local frame.
    spread_local
        The i-th default demonstration start surface point in the local frame.
    """

    name: str
    description: str
    tool_radius_m: float
    plates: tuple[Plate, ...]
    goal: Goal
    push_direction: FloatArray
    duration_s: float
    pose: Pose
    sample_local: LocalSampler
    spread_local: LocalSpread

    def surface_gaps_m(self, point_m: npt.ArrayLike) -> FloatArray:
        """Height of a point above each plate's plane, metres, shape (P,)."""
        point = np.asarray(point_m, dtype=np.float64)
        if not self.plates:
            return np.zeros(0)
        normals = np.array([plate.normal for plate in self.plates])
        offsets = np.array([plate.offset_m for plate in self.plates])
        gaps: FloatArray = normals @ point - offsets
        return gaps

    def touching_plates(self, point_m: npt.ArrayLike, tolerance_m: float) -> tuple[Plate, ...]:
        """The plates whose top faces the surface point lies on, nearest first; may be empty.

        A point lies on a face when it is within ``tolerance_m`` of its plane, inside its
        extent, and no plate's plane is more than ``tolerance_m`` above it (not covered by
        a neighbour). Where faces meet (an edge, a funnel's vertex) the point is on all of
        them: their gaps differ only by rounding (0 and 3.5e-18 m at the funnel's vertex,
        with the order changing between CPUs), so faces within ``TIE_M`` of the nearest are
        all returned, in the scene's plate order. No decision rests on which of them is
        nearest.
        """
        point = np.asarray(point_m, dtype=np.float64)
        gaps = self.surface_gaps_m(point)
        if gaps.size == 0 or gaps.min() < -tolerance_m:
            return ()
        on_face = [
            (abs(float(gap)), plate)
            for gap, plate in zip(gaps, self.plates, strict=True)
            if abs(gap) <= tolerance_m and plate.covers(point, tolerance_m)
        ]
        if not on_face:
            return ()
        nearest = min(gap for gap, _ in on_face)
        return tuple(plate for gap, plate in on_face if gap <= nearest + TIE_M)

    def tool_centre_m(
        self, surface_point_m: npt.ArrayLike, tolerance_m: float = ON_SURFACE_TOLERANCE_M
    ) -> FloatArray:
        """The tool centre that touches the scene at a chosen surface point, shape (3,).

        In free space (no plates) the point is the tool centre itself.

        Raises
        ------
        StartOffSurfaceError
            If the point is not 3 finite numbers, or not on a plate's top face.
        """
        point = np.asarray(surface_point_m, dtype=np.float64).reshape(-1)
        shown = "[" + ", ".join(f"{v:.4g}" for v in point) + "]"
        if point.shape != (3,) or not np.isfinite(point).all():
            raise StartOffSurfaceError(f"start {shown} is not 3 finite coordinates")
        if not self.plates:
            return point.copy()
        plates = self.touching_plates(point, tolerance_m)
        if not plates:
            gaps = self.surface_gaps_m(point)
            raise StartOffSurfaceError(
                f"start {shown} m is off the surfaces of scene {self.name!r} (nearest plane "
                f"{1e3 * float(np.min(np.abs(gaps))):.1f} mm away, lowest "
                f"{1e3 * float(gaps.min()):+.1f} mm; a start must lie on a plate within "
                f"{1e3 * tolerance_m:g} mm)"
            )
        # On an edge or a vertex the tool approaches along the mean of the faces' normals
        # (then moves out of any plate it would still penetrate): symmetric, so the
        # answer does not depend on which face rounding puts first.
        normal = np.mean([plate.normal for plate in plates], axis=0)
        normal /= np.linalg.norm(normal)
        return self._out_of_plates(point + self.tool_radius_m * normal, normal)

    def check_tool_centre(
        self, centre_m: npt.ArrayLike, tolerance_m: float = ON_SURFACE_TOLERANCE_M
    ) -> FloatArray:
        """Check that a tool centre touches the scene without penetrating it; return it.

        In free space every finite point is a valid start.

        Raises
        ------
        StartOffSurfaceError
            If the centre is not 3 finite coordinates, the tool would penetrate a plate by
            more than ``tolerance_m``, or no plate's face is within ``tolerance_m`` of it.
        """
        centre = np.asarray(centre_m, dtype=np.float64).reshape(-1)
        shown = "[" + ", ".join(f"{v:.4g}" for v in centre) + "]"
        if centre.shape != (3,) or not np.isfinite(centre).all():
            raise StartOffSurfaceError(f"start {shown} is not 3 finite coordinates")
        if not self.plates:
            return centre.copy()
        gaps = self.surface_gaps_m(centre) - self.tool_radius_m
        touching = [
            abs(gap) <= tolerance_m and plate.covers(centre, tolerance_m)
            for gap, plate in zip(gaps, self.plates, strict=True)
        ]
        if gaps.min() < -tolerance_m or not any(touching):
            raise StartOffSurfaceError(
                f"start {shown} m does not touch the surfaces of scene {self.name!r}: the "
                f"tool (radius {1e3 * self.tool_radius_m:g} mm) is "
                f"{1e3 * float(np.min(np.abs(gaps))):.1f} mm from the nearest plate plane "
                f"and {max(0.0, -1e3 * float(gaps.min())):.1f} mm inside the material "
                f"(tolerance {1e3 * tolerance_m:g} mm)"
            )
        return centre.copy()

    def _out_of_plates(self, centre_m: FloatArray, approach: FloatArray) -> FloatArray:
        """Move a tool centre out of every plate's half-space it penetrates.

        Lifted along ``approach`` (unit) just far enough, when that frees it from every
        plate it penetrates: exact, and at a funnel's vertex or a groove's line it is the
        rest point. Otherwise (a plate it cannot rise from, e.g. the other wall of a 90
        degree groove) plate by plate along their normals.
        """
        normals = np.array([plate.normal for plate in self.plates])
        offsets = np.array([plate.offset_m for plate in self.plates])
        penetration = offsets + self.tool_radius_m - normals @ centre_m
        inside = penetration > 1e-12
        if not inside.any():
            return centre_m.copy()
        rise = normals[inside] @ approach
        if (rise > 1e-6).all():
            lifted: FloatArray = centre_m + float(np.max(penetration[inside] / rise)) * approach
            return lifted
        centre = centre_m.copy()
        for _ in range(_PROJECTION_SWEEPS):
            moved = False
            for plate in self.plates:
                depth = plate.offset_m + self.tool_radius_m - float(plate.normal @ centre)
                if depth > 1e-12:
                    centre += depth * plate.normal
                    moved = True
            if not moved:
                break
        return centre

    def random_starts_m(self, count: int, rng: np.random.Generator) -> FloatArray:
        """Tool centres at ``count`` random points of the scene's start region, (count, 3)."""
        surface = [self.pose.point(self.sample_local(rng)) for _ in range(count)]
        return np.array([self.tool_centre_m(p) for p in surface]).reshape(count, 3)

    def demonstration_starts_m(self, count: int) -> FloatArray:
        """Tool centres of the teacher's default starts (e.g. perpendicular sides), (count, 3)."""
        surface = [self.pose.point(self.spread_local(i)) for i in range(count)]
        return np.array([self.tool_centre_m(p) for p in surface]).reshape(count, 3)


def envelope_point(plates_local: list[Plate], x_m: float, y_m: float) -> FloatArray:
    """The surface point above ``(x_m, y_m)`` of a convex scene (upper envelope of planes).

    Every plate must face upwards (normal with positive z); local frame.
    """
    heights = [
        (plate.offset_m - plate.normal[0] * x_m - plate.normal[1] * y_m) / plate.normal[2]
        for plate in plates_local
    ]
    return np.array([x_m, y_m, max(heights)])
