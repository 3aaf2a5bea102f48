import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from pipeline.compliance import bic_scores, fit_compliance, fit_line
from pipeline.geometry import angles_to_vectors

SIGMA = 0.03


def choose(phi):
    return int(np.argmin(bic_scores(np.asarray(phi, dtype=float), SIGMA)[0]))


def test_bic_matches_its_definition():
    phi = np.array([[0.1, 0.2], [-0.3, 0.05], [0.2, -0.1]])
    bic, loglik, line = bic_scores(phi, SIGMA)
    across = np.array([-line[1], line[0]])
    errors = [phi, np.outer(phi @ across, [1, 0]), np.zeros_like(phi)]
    for k, e in enumerate(errors):
        expected = -np.sum(np.log(2 * np.pi * SIGMA) + np.sum(e**2, axis=1) / (2 * SIGMA))
        assert loglik[k] == pytest.approx(expected)
        assert bic[k] == pytest.approx(k * np.log(3) - 2 * expected)


@pytest.mark.parametrize("n", [2, 3, 5, 10, 30])
def test_boundary_zero_against_one_axis(n):
    # Points on one line: S1 = 0, so 1 axis wins over 0 exactly when S0 > sigma ln n,
    # and 1 axis always beats 2 (S1 = 0 < sigma ln n).
    boundary = np.sqrt(SIGMA * np.log(n) / n)  # per-point |phi| at the boundary
    line = np.array([np.cos(0.4), np.sin(0.4)])
    assert choose(np.outer(np.full(n, boundary * 0.99), line)) == 0
    assert choose(np.outer(np.full(n, boundary * 1.01), line)) == 1


@pytest.mark.parametrize("n", [2, 3, 5, 10, 30])
def test_boundary_one_against_two_axes(n):
    # Points far along x (R) with +-b across: the line is the x axis, S1 = n b^2 and
    # S0 - S1 = n R^2 rules out 0 axes. 2 axes win exactly when S1 > sigma ln n.
    radius = 0.6
    boundary = np.sqrt(SIGMA * np.log(n) / n)
    for scale, expected in [(0.99, 1), (1.01, 2)]:
        b = boundary * scale
        across = np.where(np.arange(n) % 2 == 0, b, -b)
        if n % 2:
            across[-1] = 0.0
            b = np.sqrt(SIGMA * np.log(n) * scale**2 / (n - 1))
            across[:-1] = np.where(np.arange(n - 1) % 2 == 0, b, -b)
        phi = np.stack([np.full(n, radius), across], axis=1)
        assert choose(phi) == expected


@pytest.mark.parametrize("n", [2, 4, 10, 30])
def test_boundary_zero_against_two_axes(n):
    # Isotropic points at radius a (S1 = S0 / 2): all three models tie at
    # S0 = 2 sigma ln n; below it 0 axes win, above it 2 axes.
    boundary = np.sqrt(2 * SIGMA * np.log(n) / n)
    angles = np.arange(n) * 2 * np.pi / n if n > 2 else np.array([0.0, np.pi / 2])
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    assert choose(0.99 * boundary * directions) == 0
    assert choose(1.01 * boundary * directions) == 2


def test_single_demonstration_prefers_fewer_axes_on_ties():
    # n = 1: ln n = 0, no penalty; the line through the one point fits it exactly,
    # so 1 axis ties with 2 and wins the tie.
    assert choose([[0.3, 0.1]]) == 1
    assert choose([[0.0, 0.0]]) == 0


@seed(4)
@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=12))
def test_fit_line_is_order_free_and_unit(points):
    phi = np.array(points, dtype=float)
    line = fit_line(phi)
    assert np.linalg.norm(line) == pytest.approx(1.0)
    np.testing.assert_allclose(fit_line(phi[::-1]), line, atol=1e-9)


def test_axes_are_orthonormal_and_orthogonal_to_direction():
    direction = np.array([0.2, -0.3, -0.9])
    direction /= np.linalg.norm(direction)
    rng = np.random.default_rng(5)
    means = rng.normal(size=(4, 3)) + 2 * direction
    means /= np.linalg.norm(means, axis=1, keepdims=True)
    model = fit_compliance(means, direction, SIGMA)
    assert model.n_axes == 2
    frame = np.vstack([model.axes, direction])
    np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)


def test_one_axis_points_along_the_line():
    # Demonstrations leaning +-40 degrees about y of a -z direction: 1 axis along x.
    direction = np.array([0.0, 0.0, -1.0])
    lean = np.radians(40)
    means = np.array([[np.sin(lean), 0, -np.cos(lean)], [-np.sin(lean), 0, -np.cos(lean)]])
    model = fit_compliance(means, direction, SIGMA)
    assert model.n_axes == 1
    assert abs(model.axes[0] @ [1, 0, 0]) == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(model.phi_rad, axis=1) == pytest.approx([lean, lean])


def test_lifted_axis_is_where_the_line_meets_the_unit_circle():
    # The compliance direction at 90 degrees from the direction along u.
    direction = np.array([0.0, 0.0, 1.0])
    theta = np.array([[0.5, 0.5], [0.6, 0.6]])
    model = fit_compliance(angles_to_vectors(theta), direction, SIGMA)
    assert model.n_axes == 1
    np.testing.assert_allclose(model.axes[0], [np.sqrt(0.5), np.sqrt(0.5), 0], atol=1e-12)
