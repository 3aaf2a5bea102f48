"""Constraint regions of the desired direction, one per window (eqs. 2-3, Alg. 2).

In a window with contact, any push between ``F = -F_m / |F_m|`` and the motion ``v_a``
(widened by the human error ``alpha`` across the plane they span) explains the motion: the
spherical quadrilateral ``P = {v_a + eps, v_a - eps, F - eps, F + eps}``. In free space (small
force, or force parallel to the motion) it is the cap of radius ``alpha`` around ``v_a``.

Each region is rotated into the projection frame, projected to angular coordinates and
taken as the convex hull of its projected outline, ``Theta``. The spherical region is convex;
its azimuthal equidistant image is convex up to the slight bow of edges that face away from
the projection centre, which the hull straightens (the hull is a superset by that bow).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely

from cprim.pipeline.geometry import great_circle_points, normalize, vectors_to_angles
from cprim.schemas import LearningParams, PolygonMode
from cprim.schemas.arrays import FloatArray


@dataclass(frozen=True)
class Polygons:
    """Convex polygons in angular coordinates, one per window.

    Attributes
    ----------
    vertices_rad
        Shape (P, V, 2): closed counter-clockwise rings (vertex ``V - 1`` repeats vertex 0;
        shorter rings are padded by repeating their first vertex), radians.
    """

    vertices_rad: FloatArray

    def __len__(self) -> int:
        return int(self.vertices_rad.shape[0])

    def contains(self, point_rad: FloatArray) -> npt.NDArray[np.bool_]:
        """Which polygons contain ``point_rad`` (shape (2,)), boundary included -> (P,) bool."""
        a = self.vertices_rad[:, :-1]
        edge = self.vertices_rad[:, 1:] - a
        to_point = point_rad - a
        cross = edge[..., 0] * to_point[..., 1] - edge[..., 1] * to_point[..., 0]
        return np.asarray((cross >= -1e-12).all(axis=1))

    def as_shapely(self) -> npt.NDArray[np.object_]:
        """The polygons as an array of ``shapely.Polygon``."""
        return np.asarray(shapely.polygons(self.vertices_rad))


def constraint_corners(
    direction: FloatArray, force_n: FloatArray, alpha_rad: float
) -> tuple[FloatArray, FloatArray]:
    """The four corners of ``P`` (eq. 3) for each window.

    Parameters
    ----------
    direction
        Shape (W, 3): unit motion directions ``v_a``.
    force_n
        Shape (W, 3): measured mean forces ``F_m`` (not parallel to ``v_a``).
    alpha_rad
        Human error angle.

    Returns
    -------
    corners, eps
        Shapes (W, 4, 3) and (W, 3): ``v_a + eps, v_a - eps, F - eps, F + eps`` (not
        normalised) and the error vector ``eps`` (eq. 2), of length ``tan(alpha)``.
    """
    push = -normalize(force_n)
    eps = np.tan(alpha_rad) * normalize(np.cross(push, direction))
    corners = np.stack([direction + eps, direction - eps, push - eps, push + eps], axis=1)
    return corners, eps


def _cap_outline(direction: FloatArray, alpha_rad: float, count: int) -> FloatArray:
    # Points at angle alpha around each v_a: (W, count, 3).
    helper = np.where(np.abs(direction[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = normalize(np.cross(direction, helper))
    w = np.cross(direction, u)
    phase = 2.0 * np.pi * np.arange(count) / count
    offsets = np.cos(phase)[None, :, None] * u[:, None] + np.sin(phase)[None, :, None] * w[:, None]
    return normalize(direction[:, None] + np.tan(alpha_rad) * offsets)


def _contact_outline(
    direction: FloatArray, force_n: FloatArray, params: LearningParams
) -> FloatArray:
    corners = normalize(constraint_corners(direction, force_n, np.radians(params.alpha_deg))[0])
    if params.polygon is PolygonMode.CORNERS:
        return corners
    arcs = [
        great_circle_points(corners[:, i], corners[:, (i + 1) % 4], params.edge_samples)
        for i in range(4)
    ]
    return np.concatenate(arcs, axis=1)


def _convex_rings(points_rad: FloatArray) -> FloatArray:
    # Convex hull of each (V, 2) point set -> (W, H, 2) closed counter-clockwise rings,
    # padded by repeating the first vertex.
    hulls = shapely.orient_polygons(shapely.convex_hull(shapely.linearrings(points_rad)))
    coords, owner = shapely.get_coordinates(shapely.get_exterior_ring(hulls), return_index=True)
    starts = np.searchsorted(owner, np.arange(len(points_rad) + 1))
    position = np.arange(len(coords)) - starts[owner]
    rings = np.repeat(coords[starts[:-1]][:, None, :], int(np.diff(starts).max()), axis=1)
    rings[owner, position] = coords
    return rings


def project_regions(
    direction: FloatArray,
    force_n: FloatArray,
    free_space: npt.NDArray[np.bool_],
    projection_from_base: FloatArray,
    params: LearningParams,
) -> Polygons:
    """Build ``Theta`` for every window (Alg. 1 rows 1-5).

    Parameters
    ----------
    direction
        Shape (W, 3): unit motion directions, base frame.
    force_n
        Shape (W, 3): mean measured forces, newtons, base frame.
    free_space
        Shape (W,), bool: windows without usable contact force.
    projection_from_base
        Shape (3, 3): rotation taking base-frame vectors to the projection frame (+z centre).
    params
        ``alpha_deg``, ``polygon``, ``edge_samples``, ``ring_points``.

    Returns
    -------
    Polygons
        One convex polygon per window, in window order.
    """
    outlines: list[tuple[npt.NDArray[np.intp], FloatArray]] = []
    contact = ~free_space
    if contact.any():
        outline = _contact_outline(direction[contact], force_n[contact], params)
        outlines.append((np.flatnonzero(contact), outline))
    if free_space.any():
        outline = _cap_outline(
            direction[free_space], np.radians(params.alpha_deg), params.ring_points
        )
        outlines.append((np.flatnonzero(free_space), outline))
    groups = [
        (index, _convex_rings(vectors_to_angles(outline @ projection_from_base.T)))
        for index, outline in outlines
    ]
    width = max(rings.shape[1] for _, rings in groups)
    vertices = np.empty((len(direction), width, 2))
    for index, rings in groups:
        vertices[index, : rings.shape[1]] = rings
        vertices[index, rings.shape[1] :] = rings[:, :1]
    return Polygons(vertices_rad=vertices)
