"""The desired direction from the constraint polygons (Alg. 1 rows 6-22).

In words: docs/algorithm.md#voting-and-the-consensus and the sections after it.

Voting counts, for every cell of a grid, the polygons containing the cell's centre, with a
vectorised scanline rasteriser (:func:`vote`): no Python loop over cells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from scipy.optimize import linprog
from scipy.signal import fftconvolve

from cprim.pipeline.constraints import Polygons
from cprim.pipeline.errors import EmptyIntersectionError
from cprim.schemas.arrays import FloatArray, IntArray


@dataclass(frozen=True)
class VoteGrid:
    """Votes per grid cell.

    Attributes
    ----------
    origin_rad
        Shape (2,): (theta_x, theta_y) of the lower-left corner of cell (0, 0).
    cell_rad
        Cell size, radians.
    counts
        Shape (rows, columns), int: polygons containing each cell centre; row index runs
        along theta_y, column index along theta_x.
    """

    origin_rad: FloatArray
    cell_rad: float
    counts: IntArray

    def centers(self, rows: IntArray, columns: IntArray) -> FloatArray:
        """Cell centres (K, 2) of the given row and column indices (K,)."""
        return self.origin_rad + self.cell_rad * (np.stack([columns, rows], axis=-1) + 0.5)


def vote(polygons: Polygons, cell_rad: float) -> VoteGrid:
    """Count, per grid cell, the polygons containing its centre (Alg. 1 rows 6-13).

    A scanline rasteriser with signed crossings: every edge crossing a row's centre line
    marks +1 (an edge going down: the interior of a counter-clockwise ring starts there) or
    -1 (going up: it ends) at the first cell centre right of the crossing; a cumulative sum
    along the row gives the counts. Each edge's rows are found from its y-range, so the
    work is proportional to the crossings, with no loop over cells, rows or polygons.
    """
    vertices = polygons.vertices_rad
    low = vertices.reshape(-1, 2).min(axis=0)
    high = vertices.reshape(-1, 2).max(axis=0)
    columns, rows = np.maximum(np.ceil((high - low) / cell_rad).astype(int), 1)
    start, end = vertices[:, :-1].reshape(-1, 2), vertices[:, 1:].reshape(-1, 2)

    def first_center_at_or_above(value: FloatArray, axis: int, size: int) -> IntArray:
        # Index of the first cell whose centre is >= value along an axis, clipped.
        index = np.ceil((value - low[axis]) / cell_rad - 0.5)
        clipped: IntArray = np.clip(index, 0, size).astype(np.int64)
        return clipped

    # Half-open rule: an edge crosses the rows whose centre y is in [min y, max y).
    row_begin = first_center_at_or_above(np.minimum(start[:, 1], end[:, 1]), 1, rows)
    row_end = first_center_at_or_above(np.maximum(start[:, 1], end[:, 1]), 1, rows)
    count = row_end - row_begin
    edge = np.repeat(np.arange(len(start)), count)
    offset = np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count)
    row = row_begin[edge] + offset
    a, b = start[edge], end[edge]
    y = low[1] + cell_rad * (row + 0.5)
    x = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    sign = np.where(b[:, 1] < a[:, 1], 1.0, -1.0)
    # Cell j is inside when the crossing on its left is x <= centre_j: mark at that j.
    column = first_center_at_or_above(x, 0, columns)
    marks = np.bincount(row * (columns + 1) + column, weights=sign, minlength=rows * (columns + 1))
    counts = np.cumsum(marks.reshape(rows, columns + 1)[:, :columns], axis=1)
    return VoteGrid(origin_rad=low, cell_rad=cell_rad, counts=np.rint(counts).astype(np.int64))


def vector_median_cell(mask: npt.NDArray[np.bool_]) -> tuple[int, int]:
    """Row and column of the vector median of the ``True`` cells of ``mask``.

    The vector median (Astola et al. 1990) is the member minimising the sum of distances to
    all members. On a grid that sum is a convolution of the mask with the distance kernel,
    done by FFT: exact up to rounding, O(cells log cells) instead of O(members^2). Values
    within a relative 1e-9 of the minimum are ties, and ties go to the first cell in
    row-major order.
    """
    rows, columns = np.nonzero(mask)
    r0, c0 = rows.min(), columns.min()
    box = mask[r0 : rows.max() + 1, c0 : columns.max() + 1].astype(np.float64)
    height, width = box.shape
    dy, dx = np.mgrid[1 - height : height, 1 - width : width]
    sums = fftconvolve(box, np.hypot(dy, dx), mode="valid")
    sums = np.where(box > 0.0, sums, np.inf)
    best = np.flatnonzero(sums.ravel() <= sums.min() * (1.0 + 1e-9) + 1e-9)[0]
    row, column = np.unravel_index(best, box.shape)
    return int(row + r0), int(column + c0)


def consensus_point(grid: VoteGrid) -> FloatArray:
    """The vector median of the cells with the most votes (Alg. 1 rows 14-15) -> (2,)."""
    row, column = vector_median_cell(grid.counts == grid.counts.max())
    center: FloatArray = grid.centers(np.array([row]), np.array([column]))[0]
    return center


def intersection(polygons: Polygons, inliers: np.ndarray) -> FloatArray:
    """Phi, the intersection of the inlier polygons (Alg. 1 row 21).

    Returns
    -------
    numpy.ndarray
        Shape (V, 2): counter-clockwise vertices of the convex polygon Phi (not closed).

    Raises
    ------
    EmptyIntersectionError
        The inlier polygons share no area.
    """
    phi = shapely.intersection_all(polygons.as_shapely()[inliers])
    if phi.is_empty or phi.area <= 0.0 or phi.geom_type != "Polygon":
        raise EmptyIntersectionError(
            f"the {int(np.sum(inliers))} consensus constraint polygons share no area"
        )
    ring = shapely.get_coordinates(shapely.orient_polygons(phi).exterior)[:-1]
    return np.asarray(ring, dtype=np.float64)


def halfplanes(vertices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Inward unit normals (E, 2) and offsets (E,) of a CCW convex polygon: inside is n.x >= c."""
    edges = np.roll(vertices, -1, axis=0) - vertices
    length = np.linalg.norm(edges, axis=1)
    keep = length > 1e-12
    normals = np.stack([-edges[keep, 1], edges[keep, 0]], axis=1) / length[keep, None]
    return normals, np.einsum("ij,ij->i", normals, vertices[keep])


def _clip(vertices: FloatArray, normals: FloatArray, offsets: FloatArray) -> FloatArray:
    # Sutherland-Hodgman: the part of a convex polygon with normals . x >= offsets.
    for normal, offset in zip(normals, offsets, strict=True):
        if len(vertices) == 0:
            break
        side = vertices @ normal - offset
        following = np.roll(vertices, -1, axis=0)
        side_next = np.roll(side, -1)
        inside, inside_next = side >= 0.0, side_next >= 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            crossing = vertices + (following - vertices) * (side / (side - side_next))[:, None]
        # Each edge emits its start if inside, then its crossing point if it changes side.
        emitted = np.stack([vertices, crossing], axis=1).reshape(-1, 2)
        keep = np.stack([inside, inside != inside_next], axis=1).reshape(-1)
        vertices = emitted[keep]
    return vertices


def _centroid(vertices: FloatArray) -> tuple[FloatArray, float]:
    # Area centroid; relative to the vertex mean, so that tiny polygons keep their digits.
    origin = vertices.mean(axis=0)
    x, y = vertices[:, 0] - origin[0], vertices[:, 1] - origin[1]
    x_next, y_next = np.roll(x, -1), np.roll(y, -1)
    cross = x * y_next - x_next * y
    area = 0.5 * float(cross.sum())
    if area <= 0.0:
        return origin, 0.0
    cx = float(((x + x_next) * cross).sum()) / (6.0 * area)
    cy = float(((y + y_next) * cross).sum()) / (6.0 * area)
    return origin + np.array([cx, cy]), area


def chebyshev_center(vertices: FloatArray, tolerance_rad: float) -> tuple[FloatArray, float]:
    """Centre and radius of the largest circle inside the convex polygon Phi (an LP).

    The centre is not unique when Phi is elongated: in a band between two parallel edges
    every point of a segment is optimal, and when the edges are nearly parallel (noise) the
    unique optimum jumps along the band with the slightest tilt. The tie-break is the middle
    of the set of *near-optimal* centres: the centroid of the centres whose margin is within
    ``tolerance_rad`` of the best one. Margins closer than the resolution of the
    constraints are indistinguishable; the learning passes one vote-grid cell. The result
    is unique, continuous in the data and equivariant under rotations and reflections, so a
    symmetric Phi gives the symmetric answer; with a tiny tolerance it tends to the middle
    of the exactly optimal set (a point or a segment). If the tolerance exceeds the radius,
    every point of Phi qualifies and the centre is Phi's centroid.

    Parameters
    ----------
    vertices
        Shape (V, 2): counter-clockwise vertices of a convex polygon, radians.
    tolerance_rad
        Margins within this of the best count as optimal, radians (> 0).

    Returns
    -------
    center, radius
        Shape (2,) and the radius (the margin of the chosen direction), radians.
    """
    normals, offsets = halfplanes(vertices)
    # maximise r subject to n_i . x - r >= c_i  <=>  -n_i . x + r <= -c_i
    a_ub = np.hstack([-normals, np.ones((len(normals), 1))])
    result = linprog(
        c=[0.0, 0.0, -1.0],
        A_ub=a_ub,
        b_ub=-offsets,
        bounds=[(None, None), (None, None), (0.0, None)],
        method="highs",
    )
    if not result.success:
        raise EmptyIntersectionError(f"Chebyshev centre of Phi not found: {result.message}")
    solution = np.asarray(result.x, dtype=np.float64)
    center_lp = solution[:2]
    # Polish the radius on the active constraints (n_i . x - r = c_i): the LP solver's own
    # tolerance (~1e-7) is coarser than a tiny tolerance_rad.
    slack = normals @ center_lp - solution[2] - offsets
    active = slack <= 1e-6 * max(float(solution[2]), 1e-12)
    system = np.hstack([normals[active], -np.ones((int(active.sum()), 1))])
    polished = np.linalg.lstsq(system, offsets[active], rcond=None)[0]
    radius = float(polished[2]) if np.isfinite(polished).all() else float(solution[2])
    near_optimal = _clip(vertices, normals, offsets + max(radius - tolerance_rad, 0.0))
    if len(near_optimal) >= 3:
        center, area = _centroid(near_optimal)
        if area > 0.0:
            return center, radius
    return center_lp, radius
