"""The building blocks of the scenes: flat box plates, rigid poses, and rings of plates.

A scene's material is a union of thin boxes ("plates"); the top face of each is the contact
surface and its normal points to the tool's side. A mesh would collide as its convex hull
(a funnel would be filled in), so funnels are rings of tilted plates
(docs/architecture.md#the-simulated-cell). Every scene is *convex* from the tool's side:
the region the tool moves in is the intersection of the half-spaces above all plate
planes. That makes plates that run past their neighbours harmless (the overhang lies
under a neighbour), and lets :mod:`services.sim.scenes` find the surface as an upper
envelope of planes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray

#: Thickness of every plate, metres.
PLATE_THICKNESS_M = 0.01


def rotation_about(axis: npt.ArrayLike, angle_rad: float) -> FloatArray:
    """Return the rotation matrix of ``angle_rad`` about ``axis`` (right hand), shape (3, 3)."""
    unit = np.asarray(axis, dtype=np.float64)
    unit = unit / np.linalg.norm(unit)
    x, y, z = unit
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    matrix: FloatArray = (
        np.eye(3) + math.sin(angle_rad) * cross + (1.0 - math.cos(angle_rad)) * cross @ cross
    )
    return matrix


@dataclass(frozen=True)
class Pose:
    """A rigid placement ``p -> R p + t`` of a scene's local frame in the base frame.

    Attributes
    ----------
    rotation
        Shape (3, 3): the rotation ``R``.
    translation_m
        Shape (3,): the translation ``t``, metres.
    """

    rotation: FloatArray
    translation_m: FloatArray

    @classmethod
    def identity(cls) -> Pose:
        """The pose that leaves points where they are."""
        return cls(np.eye(3), np.zeros(3))

    @classmethod
    def about_point(cls, axis: npt.ArrayLike, angle_rad: float, point_m: npt.ArrayLike) -> Pose:
        """Rotation by ``angle_rad`` about the line through ``point_m`` along ``axis``."""
        rotation = rotation_about(axis, angle_rad)
        point = np.asarray(point_m, dtype=np.float64)
        return cls(rotation, point - rotation @ point)

    @classmethod
    def shift(cls, translation_m: npt.ArrayLike) -> Pose:
        """A pure translation, metres."""
        return cls(np.eye(3), np.asarray(translation_m, dtype=np.float64))

    def point(self, point_m: npt.ArrayLike) -> FloatArray:
        """Map a point (shape (3,) or (N, 3)) from the local frame to the base frame."""
        points = np.asarray(point_m, dtype=np.float64)
        mapped: FloatArray = points @ self.rotation.T + self.translation_m
        return mapped

    def vector(self, vector: npt.ArrayLike) -> FloatArray:
        """Map a direction (shape (3,) or (N, 3)) from the local frame to the base frame."""
        rotated: FloatArray = np.asarray(vector, dtype=np.float64) @ self.rotation.T
        return rotated


@dataclass(frozen=True)
class Plate:
    """A rectangular plate: a box whose top face is a contact surface.

    Attributes
    ----------
    center_m
        Shape (3,): centre of the top face, metres.
    axis_u, axis_t
        Shape (3,) each: orthonormal in-plane axes of the top face; the outward normal is
        ``axis_u x axis_t``.
    half_u_m, half_t_m
        Half extents of the top face along ``axis_u`` and ``axis_t``, metres.
    thickness_m
        Thickness of the box below the top face, metres.
    """

    center_m: FloatArray
    axis_u: FloatArray
    axis_t: FloatArray
    half_u_m: float
    half_t_m: float
    thickness_m: float = PLATE_THICKNESS_M

    @property
    def normal(self) -> FloatArray:
        """Outward unit normal of the top face (towards the tool's side), shape (3,)."""
        normal: FloatArray = np.cross(self.axis_u, self.axis_t)
        return normal

    @property
    def offset_m(self) -> float:
        """``normal . p`` for every point ``p`` of the top face's plane, metres."""
        return float(self.normal @ self.center_m)

    def placed(self, pose: Pose) -> Plate:
        """The same plate moved by ``pose``."""
        return Plate(
            pose.point(self.center_m),
            pose.vector(self.axis_u),
            pose.vector(self.axis_t),
            self.half_u_m,
            self.half_t_m,
            self.thickness_m,
        )

    def covers(self, point_m: FloatArray, tolerance_m: float) -> bool:
        """Whether the point's projection onto the plane falls inside the top face."""
        offset = point_m - self.center_m
        return bool(
            abs(float(offset @ self.axis_u)) <= self.half_u_m + tolerance_m
            and abs(float(offset @ self.axis_t)) <= self.half_t_m + tolerance_m
        )

    def mjcf(self, name: str) -> str:
        """The MJCF ``<geom>`` of the box (friction comes from the ``<default>`` class)."""
        center = self.center_m - 0.5 * self.thickness_m * self.normal
        pos = " ".join(f"{v:.9g}" for v in center)
        axes = " ".join(f"{v:.9g}" for v in (*self.axis_u, *self.axis_t))
        size = f"{self.half_u_m:.9g} {self.half_t_m:.9g} {0.5 * self.thickness_m:.9g}"
        return (
            f'<geom name="{name}" class="scene" type="box" size="{size}" pos="{pos}" '
            f'xyaxes="{axes}"/>'
        )


def ring(
    *,
    sides: int,
    slope_rad: float,
    inner_radius_m: float,
    outer_radius_m: float,
    inner_height_m: float,
    overlap_m: float = 0.005,
) -> list[Plate]:
    """One ring of a polygonal funnel around the z axis: ``sides`` plates at ``slope_rad``.

    Face ``k`` faces the axis from azimuth ``2 pi k / sides``; along its mid-line it rises
    from ``inner_height_m`` at distance ``inner_radius_m`` from the axis to distance
    ``outer_radius_m`` at ``slope_rad`` from horizontal. The plates are as wide as the
    polygon's side at the outer radius (plus 2 %) and reach ``overlap_m`` inwards past the
    inner radius (under the next ring, or past the apex), so the ring has no gaps.

    Returns
    -------
    list of Plate
        The plates, local frame of the funnel.
    """
    cos_s, sin_s = math.cos(slope_rad), math.sin(slope_rad)
    slant_m = (outer_radius_m - inner_radius_m) / cos_s
    half_u = 0.5 * (slant_m + overlap_m)
    half_t = 1.02 * outer_radius_m * math.tan(math.pi / sides)
    plates = []
    for k in range(sides):
        azimuth = 2.0 * math.pi * k / sides
        radial = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
        up_slope = cos_s * radial + np.array([0.0, 0.0, sin_s])
        lateral = np.array([-math.sin(azimuth), math.cos(azimuth), 0.0])
        inner = inner_radius_m * radial + np.array([0.0, 0.0, inner_height_m])
        center = inner + (half_u - overlap_m) * up_slope
        plates.append(Plate(center, up_slope, lateral, half_u, half_t))
    return plates


def groove_plates(*, wall_deg: float, slant_m: float, length_m: float) -> list[Plate]:
    """The two walls of a V-groove whose line is the x axis (local frame).

    Wall A rises towards +y, wall B towards -y, each ``wall_deg`` from horizontal
    (45 degrees: 90 degrees between the walls), ``slant_m`` wide from the groove line and
    ``length_m`` long along x, centred on the origin.
    """
    angle = math.radians(wall_deg)
    plates = []
    for side in (1.0, -1.0):
        up_slope = np.array([0.0, side * math.cos(angle), math.sin(angle)])
        along = np.array([-side, 0.0, 0.0])  # up_slope x along points out of the wall
        plates.append(
            Plate(0.5 * slant_m * up_slope, up_slope, along, 0.5 * slant_m, 0.5 * length_m)
        )
    return plates
