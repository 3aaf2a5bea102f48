"""Analytic contact scenes for synthetic demonstrations: free space, a wall, a V-groove, a cone.

Every scene lives in a base frame with z up, in metres. A scene is rigid material on one
side of a surface; the tool is on the other side. A scene answers four questions: the
nearest point of its surface (:meth:`Scene.project_m`), the signed distance to it
(:meth:`Scene.signed_distance_m`, positive on the tool's side), the outward unit normals of
the faces a point lies on (:meth:`Scene.contact_normals`; a point is on a face when it is
within :data:`ON_SURFACE_M` of it) and whether a point has reached the scene's goal
(:meth:`Scene.at_goal`). :meth:`Scene.ground_truth_direction` is the desired direction a
learner should recover.

The private ``_face`` / ``_project`` / ``_at_goal`` methods take and return tuples of plain
floats: they are the inner loop of :func:`pipeline.synthetic.demonstrate`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray, Vec3

#: Signed distance to the face that governs contact, then its outward unit normal.
Face = tuple[float, float, float, float]

#: A point is on a surface when it is within this distance of it, metres.
ON_SURFACE_M = 1e-9


def as_vec3(value: npt.ArrayLike, what: str) -> Vec3:
    """Return ``value`` as a tuple of 3 finite floats.

    Raises
    ------
    ValueError
        If ``value`` is not 3 finite numbers.
    """
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (3,) or not np.isfinite(array).all():
        raise ValueError(f"{what} must be 3 finite numbers, got {np.asarray(value).tolist()}")
    return (float(array[0]), float(array[1]), float(array[2]))


def as_unit3(value: npt.ArrayLike, what: str) -> Vec3:
    """Return ``value`` normalised to length 1, as a tuple of 3 floats.

    Raises
    ------
    ValueError
        If ``value`` is not 3 finite numbers or its norm is below 1e-12.
    """
    x, y, z = as_vec3(value, what)
    norm = math.sqrt(x * x + y * y + z * z)
    if norm < 1e-12:
        raise ValueError(f"{what} must be a non-zero vector")
    return (x / norm, y / norm, z / norm)


class Scene(ABC):
    """Rigid contact geometry that a synthetic teacher slides along (base frame, metres)."""

    #: Integration sub-steps per sample that the geometry needs (curved surfaces need more).
    min_substeps: ClassVar[int] = 1

    @abstractmethod
    def _face(self, point: Vec3) -> Face | None:
        """Signed distance to, and outward normal of, the face that governs single contact."""

    @abstractmethod
    def _project(self, point: Vec3) -> Vec3:
        """Nearest point of the surface."""

    @abstractmethod
    def _normals(self, point: Vec3) -> list[Vec3]:
        """Outward normals of the faces within ON_SURFACE_M of the point."""

    def _at_goal(self, point: Vec3, stop_radius_m: float) -> bool:  # noqa: ARG002
        return False

    def _signed_distance(self, point: Vec3) -> float:
        face = self._face(point)
        if face is None:
            return math.inf
        distance = math.dist(point, self._project(point))
        return distance if face[0] >= 0.0 else -distance

    def project_m(self, point_m: npt.ArrayLike) -> FloatArray:
        """Return the nearest point of the scene's surface (the point itself in free space).

        Parameters
        ----------
        point_m
            Shape (3,): a point in the base frame, metres.

        Returns
        -------
        numpy.ndarray
            Shape (3,): the projected point, metres.
        """
        return np.array(self._project(as_vec3(point_m, "point_m")))

    def signed_distance_m(self, point_m: npt.ArrayLike) -> float:
        """Return the distance of a point to the surface, metres; negative inside the material.

        ``inf`` in free space.
        """
        return self._signed_distance(as_vec3(point_m, "point_m"))

    def contact_normals(self, point_m: npt.ArrayLike) -> FloatArray:
        """Return the outward unit normals of the faces the point lies on.

        Parameters
        ----------
        point_m
            Shape (3,): a point in the base frame, metres. It is on a face when its distance
            to that face is at most :data:`ON_SURFACE_M`.

        Returns
        -------
        numpy.ndarray
            Shape (K, 3) with K in {0, 1, 2}: unit normals pointing to the tool's side.
        """
        normals = self._normals(as_vec3(point_m, "point_m"))
        return np.array(normals, dtype=np.float64).reshape(len(normals), 3)

    def at_goal(self, point_m: npt.ArrayLike, stop_radius_m: float) -> bool:
        """Return True when a point is within ``stop_radius_m`` of the scene's goal.

        Free space and a wall have no goal.
        """
        return self._at_goal(as_vec3(point_m, "point_m"), stop_radius_m)

    @abstractmethod
    def ground_truth_direction(self, desired_direction: npt.ArrayLike) -> FloatArray:
        """Return the unit desired direction a learner should recover, shape (3,).

        Parameters
        ----------
        desired_direction
            Shape (3,): the direction the teacher pushes in (before deviations).
        """


@dataclass(frozen=True)
class FreeSpace(Scene):
    """No contact anywhere; the ground truth is the teacher's push direction."""

    def _face(self, point: Vec3) -> Face | None:  # noqa: ARG002
        return None

    def _project(self, point: Vec3) -> Vec3:
        return point

    def _normals(self, point: Vec3) -> list[Vec3]:  # noqa: ARG002
        return []

    def ground_truth_direction(self, desired_direction: npt.ArrayLike) -> FloatArray:
        """Return the teacher's push direction, normalised; shape (3,)."""
        return np.array(as_unit3(desired_direction, "desired_direction"))


@dataclass(frozen=True)
class Wall(Scene):
    """A plane through ``point_m`` with unit ``normal`` pointing to the tool's side.

    Attributes
    ----------
    point_m
        A point of the plane, metres.
    normal
        Normal of the plane (normalised on construction), pointing away from the material.
    """

    point_m: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "point_m", as_vec3(self.point_m, "point_m"))
        object.__setattr__(self, "normal", as_unit3(self.normal, "normal"))

    def _face(self, point: Vec3) -> Face:
        nx, ny, nz = self.normal
        x, y, z = point
        px, py, pz = self.point_m
        return ((x - px) * nx + (y - py) * ny + (z - pz) * nz, nx, ny, nz)

    def _project(self, point: Vec3) -> Vec3:
        x, y, z = point
        distance, nx, ny, nz = self._face(point)
        return (x - distance * nx, y - distance * ny, z - distance * nz)

    def _normals(self, point: Vec3) -> list[Vec3]:
        return [self.normal] if abs(self._face(point)[0]) <= ON_SURFACE_M else []

    def ground_truth_direction(self, desired_direction: npt.ArrayLike) -> FloatArray:
        """Return the teacher's push direction, normalised; shape (3,).

        Sliding on a wall constrains the desired direction only to a set; the teacher's
        intent is the one answer.
        """
        return np.array(as_unit3(desired_direction, "desired_direction"))


@dataclass(frozen=True)
class VGroove(Scene):
    """Two half-planes meeting along the x axis at ``z = bottom_z_m`` (the groove line).

    Wall A is ``z - bottom_z_m = tan(wall_angle) * y`` for ``y >= 0``, wall B the mirror
    image for ``y <= 0``; each is inclined ``wall_angle_deg`` from horizontal (45 degrees
    gives 90 degrees between the walls). The material is below, the tool above. The goal
    is the groove line, where both walls touch; the ground truth is -z.

    Attributes
    ----------
    bottom_z_m
        Height of the groove line, metres.
    wall_angle_deg
        Inclination of each wall from horizontal, degrees, in (0, 90).
    """

    bottom_z_m: float = 0.0
    wall_angle_deg: float = 45.0
    min_substeps: ClassVar[int] = 2

    def __post_init__(self) -> None:
        if not math.isfinite(self.bottom_z_m):
            raise ValueError("bottom_z_m must be finite")
        if not 0.0 < self.wall_angle_deg < 90.0:
            raise ValueError(f"wall_angle_deg must be in (0, 90), got {self.wall_angle_deg}")

    @property
    def normal_a(self) -> FloatArray:
        """Outward unit normal of wall A (y > 0), shape (3,)."""
        angle = math.radians(self.wall_angle_deg)
        return np.array([0.0, -math.sin(angle), math.cos(angle)])

    @property
    def normal_b(self) -> FloatArray:
        """Outward unit normal of wall B (y < 0), shape (3,)."""
        angle = math.radians(self.wall_angle_deg)
        return np.array([0.0, math.sin(angle), math.cos(angle)])

    def surface_point_m(self, x_m: float, y_m: float) -> FloatArray:
        """Return the point of the groove's surface above ``(x_m, y_m)``, shape (3,), metres."""
        height = math.tan(math.radians(self.wall_angle_deg)) * abs(y_m)
        return np.array([x_m, y_m, self.bottom_z_m + height])

    def _face(self, point: Vec3) -> Face:
        angle = math.radians(self.wall_angle_deg)
        sin_a, cos_a = math.sin(angle), math.cos(angle)
        _, y, z = point
        side = -1.0 if y >= 0.0 else 1.0  # wall A for y >= 0, wall B for y < 0
        ny = side * sin_a
        return ((z - self.bottom_z_m) * cos_a + y * ny, 0.0, ny, cos_a)

    def _half_plane_points(self, point: Vec3) -> list[Vec3]:
        """Nearest point of wall A, then of wall B (each a half-plane)."""
        x, y, z = point
        angle = math.radians(self.wall_angle_deg)
        sin_a, cos_a = math.sin(angle), math.cos(angle)
        points: list[Vec3] = []
        for side in (-1.0, 1.0):
            ny = side * sin_a
            distance = (z - self.bottom_z_m) * cos_a + y * ny
            py, pz = y - distance * ny, z - distance * cos_a
            if py * side > 0.0:  # beyond the groove line: the line is the nearest point
                py, pz = 0.0, self.bottom_z_m
            points.append((x, py, pz))
        return points

    def _project(self, point: Vec3) -> Vec3:
        return min(self._half_plane_points(point), key=lambda near: math.dist(near, point))

    def _normals(self, point: Vec3) -> list[Vec3]:
        normals: list[Vec3] = []
        for near, normal in zip(
            self._half_plane_points(point), (self.normal_a, self.normal_b), strict=True
        ):
            if math.dist(near, point) <= ON_SURFACE_M:
                normals.append(as_vec3(normal, "normal"))
        return normals

    def _at_goal(self, point: Vec3, stop_radius_m: float) -> bool:
        return abs(point[1]) < stop_radius_m

    def ground_truth_direction(self, desired_direction: npt.ArrayLike) -> FloatArray:  # noqa: ARG002
        """Return -z, down into the groove; shape (3,)."""
        return np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class Cone(Scene):
    """A straight-sided funnel opening upward around the vertical axis through ``apex_m``.

    The surface is ``z - apex_z = tan(slope) * r``, with ``r`` the distance to the axis; the
    material is outside and below, the tool inside. The goal is the axis (the apex is the
    bottom); the ground truth is -z.

    Attributes
    ----------
    apex_m
        The apex, metres.
    slope_deg
        Inclination of the wall from horizontal, degrees, in (0, 90).
    """

    apex_m: Vec3 = (0.0, 0.0, 0.0)
    slope_deg: float = 45.0
    min_substeps: ClassVar[int] = 4

    def __post_init__(self) -> None:
        object.__setattr__(self, "apex_m", as_vec3(self.apex_m, "apex_m"))
        if not 0.0 < self.slope_deg < 90.0:
            raise ValueError(f"slope_deg must be in (0, 90), got {self.slope_deg}")

    def surface_point_m(self, radius_m: float, azimuth_deg: float) -> FloatArray:
        """Return the surface point at distance ``radius_m`` from the axis, shape (3,), metres.

        ``azimuth_deg`` is measured from +x towards +y.
        """
        azimuth = math.radians(azimuth_deg)
        ax, ay, az = self.apex_m
        height = math.tan(math.radians(self.slope_deg)) * radius_m
        return np.array(
            [ax + radius_m * math.cos(azimuth), ay + radius_m * math.sin(azimuth), az + height]
        )

    def normal_at(self, point_m: npt.ArrayLike) -> FloatArray:
        """Return the outward unit normal of the generator through a point, shape (3,).

        On the axis, where every generator touches, the resultant direction +z is returned.
        """
        return np.array(self._face(as_vec3(point_m, "point_m"))[1:])

    def _face(self, point: Vec3) -> Face:
        slope = math.radians(self.slope_deg)
        sin_s, cos_s = math.sin(slope), math.cos(slope)
        ax, ay, az = self.apex_m
        dx, dy, dz = point[0] - ax, point[1] - ay, point[2] - az
        radius = math.hypot(dx, dy)
        if radius == 0.0:
            return (dz, 0.0, 0.0, 1.0)
        return (dz * cos_s - radius * sin_s, -sin_s * dx / radius, -sin_s * dy / radius, cos_s)

    def _project(self, point: Vec3) -> Vec3:
        slope = math.radians(self.slope_deg)
        sin_s, cos_s = math.sin(slope), math.cos(slope)
        ax, ay, az = self.apex_m
        dx, dy, dz = point[0] - ax, point[1] - ay, point[2] - az
        radius = math.hypot(dx, dy)
        along = radius * cos_s + dz * sin_s  # coordinate along the generator from the apex
        if along <= 0.0:
            return (ax, ay, az)
        ux, uy = (dx / radius, dy / radius) if radius > 0.0 else (1.0, 0.0)
        return (ax + along * cos_s * ux, ay + along * cos_s * uy, az + along * sin_s)

    def _normals(self, point: Vec3) -> list[Vec3]:
        if math.dist(point, self._project(point)) > ON_SURFACE_M:
            return []
        _, nx, ny, nz = self._face(point)
        return [(nx, ny, nz)]

    def _at_goal(self, point: Vec3, stop_radius_m: float) -> bool:
        return math.hypot(point[0] - self.apex_m[0], point[1] - self.apex_m[1]) < stop_radius_m

    def ground_truth_direction(self, desired_direction: npt.ArrayLike) -> FloatArray:  # noqa: ARG002
        """Return -z, down the funnel's axis; shape (3,)."""
        return np.array([0.0, 0.0, -1.0])
