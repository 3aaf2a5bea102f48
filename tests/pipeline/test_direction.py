import numpy as np
import pytest
import shapely
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from cprim.pipeline.constraints import Polygons
from cprim.pipeline.direction import chebyshev_center, intersection, vector_median_cell, vote
from cprim.pipeline.errors import EmptyIntersectionError


def convex_polygons(rng, count):
    # Random convex polygons as padded closed CCW rings, like constraints.Polygons.
    rings = []
    for _ in range(count):
        center = rng.uniform(-0.3, 0.3, 2)
        points = center + rng.normal(scale=rng.uniform(0.02, 0.2), size=(rng.integers(3, 12), 2))
        hull = shapely.orient_polygons(shapely.convex_hull(shapely.multipoints(points)))
        rings.append(shapely.get_coordinates(hull.exterior))
    width = max(len(r) for r in rings)
    return Polygons(
        np.stack([np.vstack([r, np.repeat(r[:1], width - len(r), axis=0)]) for r in rings])
    )


def brute_force_votes(polygons, grid):
    rows, columns = grid.counts.shape
    jj, ii = np.meshgrid(np.arange(columns), np.arange(rows))
    centers = grid.centers(ii.ravel(), jj.ravel())
    shapes = polygons.as_shapely()
    counts = sum(shapely.contains_xy(p, centers[:, 0], centers[:, 1]).astype(int) for p in shapes)
    return counts.reshape(rows, columns)


@seed(11)
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40), st.sampled_from([0.5, 1.0, 2.0]))
def test_vote_equals_point_in_polygon_counts(rng_seed, count, cell_deg):
    polygons = convex_polygons(np.random.default_rng(rng_seed), count)
    grid = vote(polygons, np.radians(cell_deg))
    expected = brute_force_votes(polygons, grid)
    # Cell centres exactly on an edge may go either way; they are measure zero.
    assert np.mean(grid.counts != expected) < 1e-3
    assert grid.counts.max() <= count


@seed(12)
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_vector_median_cell_is_the_pairwise_minimiser(rng_seed):
    rng = np.random.default_rng(rng_seed)
    mask = rng.random((rng.integers(1, 25), rng.integers(1, 25))) < rng.uniform(0.05, 0.9)
    if not mask.any():
        mask[0, 0] = True
    row, column = vector_median_cell(mask)
    cells = np.argwhere(mask).astype(float)
    sums = np.linalg.norm(cells[:, None] - cells[None], axis=-1).sum(axis=1)
    assert mask[row, column]
    mine = np.linalg.norm(cells - [row, column], axis=1).sum()
    assert mine == pytest.approx(sums.min(), rel=1e-9)


def test_chebyshev_center_of_a_triangle_is_the_incentre():
    vertices = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    center, radius = chebyshev_center(vertices, 1e-9)
    assert radius == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(center, [1.0, 1.0], atol=1e-6)


def test_chebyshev_tie_break_takes_the_middle_of_a_band():
    # A 0.6 x 0.2 rectangle: every point of the segment y = 0, |x| <= 0.2 is optimal.
    vertices = np.array([[-0.3, -0.1], [0.3, -0.1], [0.3, 0.1], [-0.3, 0.1]]) + np.array(
        [0.05, 0.02]
    )
    center, radius = chebyshev_center(vertices, 1e-9)
    assert radius == pytest.approx(0.1, abs=1e-9)
    np.testing.assert_allclose(center, [0.05, 0.02], atol=1e-7)


def test_chebyshev_tie_break_is_symmetric_for_a_symmetric_trapezoid():
    # Mirror-symmetric about x = 0, elongated along y: the optimal set is a segment on x = 0.
    vertices = np.array([[-0.1, -0.5], [0.1, -0.5], [0.1, 0.4], [0.0, 0.55], [-0.1, 0.4]])
    center, radius = chebyshev_center(vertices, 1e-9)
    assert radius == pytest.approx(0.1, abs=1e-9)
    assert center[0] == pytest.approx(0.0, abs=1e-9)
    mirrored, _ = chebyshev_center((vertices * [-1, 1])[::-1], 1e-9)
    # Equal up to the resolution that the 1e-9 slack gives the near-optimal set.
    np.testing.assert_allclose(mirrored, center * [-1, 1], atol=1e-7)
    # The optimal segment runs from y = -0.4 to y = 0.4 - (distance to the roof): its middle.
    lp_only_would_pick_an_end = abs(center[1]) > 0.2
    assert not lp_only_would_pick_an_end


def test_near_optimal_tolerance_steadies_a_nearly_parallel_band():
    # A band whose long sides converge slightly: the exact optimum sits at the wide end,
    # the near-optimal middle moves towards the band's middle as the tolerance grows.
    vertices = np.array([[-0.5, -0.1], [0.5, -0.098], [0.5, 0.098], [-0.5, 0.1]])
    exact, radius = chebyshev_center(vertices, 1e-9)
    assert exact[0] < -0.35
    tolerant, same_radius = chebyshev_center(vertices, 0.01)
    assert same_radius == radius
    assert abs(tolerant[0]) < 0.2
    assert tolerant[1] == pytest.approx(0.0, abs=1e-9)


def test_tolerance_beyond_the_radius_gives_the_centroid():
    vertices = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    center, radius = chebyshev_center(vertices, 5.0)
    assert radius == pytest.approx(1.0)
    np.testing.assert_allclose(center, [1.0, 4.0 / 3.0])


def test_intersection_of_disjoint_polygons_is_an_error():
    a = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)
    polygons = Polygons(np.stack([a, a + 2.0]))
    with pytest.raises(EmptyIntersectionError, match="share no area"):
        intersection(polygons, np.array([True, True]))
