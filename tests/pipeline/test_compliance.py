import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from cprim.pipeline.compliance import bic_scores, contact_deflections, fit_compliance, fit_line
from cprim.pipeline.geometry import angles_to_vectors, rotation_to_z, vectors_to_angles

SIGMA = 0.03


def fit_on_motion(means, direction):
    # Alg. 4 as printed: every deviation counts (psi = phi, no line spread).
    phi = vectors_to_angles(means @ rotation_to_z(direction).T)
    return fit_compliance(means, direction, SIGMA, psi_rad=phi, spread_rad=np.zeros(len(phi)))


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
    model = fit_on_motion(means, direction)
    assert model.n_axes == 2
    frame = np.vstack([model.axes, direction])
    np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)


def test_one_axis_points_along_the_line():
    # Demonstrations leaning +-40 degrees about y of a -z direction: 1 axis along x.
    direction = np.array([0.0, 0.0, -1.0])
    lean = np.radians(40)
    means = np.array([[np.sin(lean), 0, -np.cos(lean)], [-np.sin(lean), 0, -np.cos(lean)]])
    model = fit_on_motion(means, direction)
    assert model.n_axes == 1
    assert abs(model.axes[0] @ [1, 0, 0]) == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(model.phi_rad, axis=1) == pytest.approx([lean, lean])


def test_lifted_axis_is_where_the_line_meets_the_unit_circle():
    # The compliance direction at 90 degrees from the direction along u.
    direction = np.array([0.0, 0.0, 1.0])
    theta = np.array([[0.5, 0.5], [0.6, 0.6]])
    model = fit_on_motion(angles_to_vectors(theta), direction)
    assert model.n_axes == 1
    np.testing.assert_allclose(model.axes[0], [np.sqrt(0.5), np.sqrt(0.5), 0], atol=1e-12)


DOWN = np.array([0.0, 0.0, -1.0])


def slide(deflection_deg, azimuth_deg, *, across_deg=0.0, mu=0.25, normal_n=5.0):
    """One window sliding down a surface: the motion leans ``deflection_deg`` from -z
    towards ``azimuth_deg``, plus ``across_deg`` across that plane; the force is the
    surface's normal force (outward, towards the motion's lean) and friction."""
    lean = np.radians(deflection_deg)
    azimuth = np.radians(azimuth_deg)
    outward = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    side = np.array([-np.sin(azimuth), np.cos(azimuth), 0.0])
    motion = np.sin(lean) * outward - np.cos(lean) * DOWN * -1
    motion = np.cos(np.radians(across_deg)) * motion + np.sin(np.radians(across_deg)) * side
    motion /= np.linalg.norm(motion)
    normal = np.cross(side, motion)  # in the lean plane, across the motion
    normal *= np.sign(normal @ outward)
    return motion, normal_n * (normal - mu * motion)


def deflections(windows, owner, contact=None):
    motion = np.array([w[0] for w in windows])
    force = np.array([w[1] for w in windows])
    contact = np.ones(len(windows), dtype=bool) if contact is None else np.asarray(contact)
    owner = np.asarray(owner)
    return contact_deflections(
        DOWN, motion, force, contact=contact, owner=owner, count=owner.max() + 1, residual_n=1.0
    )


@seed(11)
@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 40.0), st.floats(-180.0, 180.0)), min_size=2, max_size=10))
def test_free_space_never_needs_compliance(leans):
    # However far free-space motions scatter, no contact force deflected them: 0 axes.
    windows = [slide(lean, azimuth) for lean, azimuth in leans]
    owner = np.arange(len(windows))
    psi, spread = deflections(windows, owner, contact=np.zeros(len(windows), dtype=bool))
    assert np.all(psi == 0.0)
    assert np.all(spread == 0.0)
    means = np.array([w[0] for w in windows])
    assert fit_compliance(means, DOWN, SIGMA, psi_rad=psi, spread_rad=spread).n_axes == 0


def test_contact_explains_only_the_deflection_along_its_force():
    # 45 degrees down a wall facing +x, and 12 degrees of teaching error across it.
    psi, _ = deflections([slide(45.0, 0.0, across_deg=12.0)], [0])
    motion = slide(45.0, 0.0, across_deg=12.0)[0]
    delta = vectors_to_angles((rotation_to_z(DOWN) @ motion)[None])[0]
    outward = rotation_to_z(DOWN) @ [1.0, 0.0, 0.0]
    along = outward[:2] / np.linalg.norm(outward[:2])
    across = np.array([-along[1], along[0]])
    assert psi[0] @ across == pytest.approx(0.0, abs=1e-12)  # the error across: not explained
    assert psi[0] @ along == pytest.approx(delta @ along, rel=1e-9)  # the lean along the force


def test_friction_alone_and_motion_into_the_surface_explain_nothing():
    # Friction acts along the motion: without a normal force nothing deflects the tool
    # (sliding along a groove's bottom line); a contact never pulls the tool towards it.
    motion, _ = slide(60.0, 0.0)
    friction_only = (motion, -3.0 * motion)
    into = (motion, -slide(60.0, 0.0)[1])
    psi, _ = deflections([friction_only, into], [0, 1])
    np.testing.assert_allclose(psi, 0.0, atol=1e-12)


@pytest.mark.parametrize("n", [2, 4, 8])
def test_one_wall_with_teaching_error_across_gives_one_axis(n):
    # A person's error across the wall (+-12 deg) scattered the old Alg. 4 into 2 axes.
    windows = [slide(50.0, 90.0, across_deg=12.0 * (-1) ** i) for i in range(n)]
    means = np.array([w[0] for w in windows])
    psi, spread = deflections(windows, np.arange(n))
    assert fit_compliance(means, DOWN, SIGMA, psi_rad=psi, spread_rad=spread).n_axes == 1
    assert fit_on_motion(means, DOWN).n_axes == 2


def test_opposite_walls_give_one_axis_and_perpendicular_walls_two():
    groove = [slide(45.0, 90.0), slide(45.0, -90.0)]
    funnel = [slide(45.0, 0.0), slide(45.0, 90.0)]
    for windows, expected in [(groove, 1), (funnel, 2)]:
        means = np.array([w[0] for w in windows])
        psi, spread = deflections(windows, [0, 1])
        assert fit_compliance(means, DOWN, SIGMA, psi_rad=psi, spread_rad=spread).n_axes == expected


@pytest.mark.parametrize("n", [2, 4, 8])
def test_boundary_of_the_line_spread(n):
    # n points at radius r on lines +-delta/2 off the x axis, each with variance
    # sigma + (r s)^2: 2 axes beat 1 exactly when n r^2 sin^2(delta/2) / var > ln n.
    radius, spread = 0.7, 0.3
    variance = SIGMA + (radius * spread) ** 2
    boundary = np.arcsin(np.sqrt(variance * np.log(n) / (n * radius**2)))
    for scale, expected in [(0.99, 1), (1.01, 2)]:
        half = boundary * scale
        signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
        phi = radius * np.stack([np.full(n, np.cos(half)), signs * np.sin(half)], axis=1)
        bic = bic_scores(phi, np.full(n, variance))[0]
        assert int(np.argmin(bic)) == expected
