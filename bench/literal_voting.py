"""Alg. 1 rows 6-13 as the paper prints them: a Python loop over cells, then over polygons.

The reference for :func:`pipeline.direction.vote`. Same grid (origin, cell size, shape) and
the same "inside" rule: the cell's centre is tested by ray casting with the half-open
crossing rule, which for a convex polygon is ``x_low <= x < x_high`` on the centre's row,
exactly the interval the vectorised rasteriser fills. No bounding boxes, no early exits,
no numpy in the loop: this is the cost of the literal algorithm.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from cprim.pipeline.constraints import Polygons
from cprim.pipeline.direction import VoteGrid
from cprim.schemas.arrays import IntArray

Ring = list[tuple[float, float]]


def inside(x: float, y: float, ring: Ring) -> bool:
    """Ray casting (crossing number) of ``(x, y)`` against a closed ring ``[v0, ..., v0]``."""
    crossings = 0
    for (ax, ay), (bx, by) in pairwise(ring):
        if (ay <= y) != (by <= y):  # the edge crosses the row, half-open in y
            x_cross = ax + (y - ay) * (bx - ax) / (by - ay)
            if x < x_cross:  # the crossing lies to the right of the point
                crossings += 1
    return crossings % 2 == 1


def literal_vote(polygons: Polygons, like: VoteGrid) -> IntArray:
    """``G(i, j)`` for every cell of ``like``'s grid (Alg. 1 rows 6-13), cell by cell."""
    rows, columns = like.counts.shape
    x0, y0 = (float(v) for v in like.origin_rad)
    cell = like.cell_rad
    rings: list[Ring] = [
        [(float(x), float(y)) for x, y in ring] for ring in polygons.vertices_rad.tolist()
    ]
    grid = [[0] * columns for _ in range(rows)]  # row 6: G(i, j) = 0 for all i, j
    for i in range(rows):  # row 7: each cell (i, j) in G
        y = y0 + cell * (i + 0.5)
        for j in range(columns):
            x = x0 + cell * (j + 0.5)
            for ring in rings:  # row 8: each Theta
                if inside(x, y, ring):  # row 9: (i, j) inside Theta
                    grid[i][j] += 1  # row 10
    return np.array(grid, dtype=np.int64)
