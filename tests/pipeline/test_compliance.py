import numpy as np
import pytest
from hypothesis import assume, given, seed, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from cprim.pipeline.compliance import (
    BIC_PARAMETERS,
    bic_scores,
    contact_deflections,
    fit_compliance,
    fit_line,
)
from cprim.pipeline.geometry import angles_to_vectors, rotation_to_z, vectors_to_angles

SIGMA = 0.03


def fit_on_motion(means, direction):
    # Alg. 4 as printed: every deviation counts (psi = phi, no line spread).
    phi = vectors_to_angles(means @ rotation_to_z(direction).T)
    return fit_compliance(means, direction, SIGMA, psi_rad=phi, spread_rad=np.zeros(len(phi)))


def choose(phi):
    return int(np.argmin(bic_scores(np.asarray(phi, dtype=float), SIGMA)[0]))


def crossing(target):
    """The x > 1 where the per-point gain g(x) = x - 1 - ln x equals ``target`` > 0."""
    return brentq(lambda x: x - 1.0 - np.log(x) - target, 1.0 + 1e-12, 1e6)


def log_normal(points, covariances):
    """Sum of log N(points_j; 0, covariances_j), straight from the density."""
    total = 0.0
    for x, c in zip(points, covariances, strict=True):
        total += (
            -np.log(2 * np.pi) - 0.5 * np.log(np.linalg.det(c)) - 0.5 * x @ np.linalg.solve(c, x)
        )
    return total


@pytest.mark.parametrize("equal", [True, False])
def test_scores_are_the_marginal_likelihoods_at_their_maximum(equal):
    # Each model is psi_j ~ N(0, var_j (I + T)) with T of rank 0, 1, 2; its score is the
    # density at the fitted T, and no other T of that rank does better.
    phi = np.array([[0.1, 0.2], [-0.3, 0.05], [0.2, -0.1], [0.4, 0.3]])
    variance = np.full(4, SIGMA) if equal else np.array([0.03, 0.05, 0.04, 0.07])
    bic, loglik, line = bic_scores(phi, variance)
    scaled = phi / np.sqrt(variance)[:, None]
    values, vectors = np.linalg.eigh(scaled.T @ scaled / 4)
    values, vectors = values[::-1], vectors[:, ::-1]
    for rank in range(3):
        spread = sum(
            max(0.0, values[i] - 1) * np.outer(vectors[:, i], vectors[:, i]) for i in range(rank)
        )
        covariances = [v * (np.eye(2) + spread) for v in variance]
        assert loglik[rank] == pytest.approx(log_normal(phi, covariances), rel=1e-12)
        assert bic[rank] == pytest.approx(BIC_PARAMETERS[rank] * np.log(4) - 2 * loglik[rank])
        rng = np.random.default_rng(rank)
        for _ in range(20):
            if rank == 0:
                break
            basis = np.linalg.qr(rng.normal(size=(2, 2)))[0][:, :rank]
            other = basis @ np.diag(rng.uniform(0, 8, rank)) @ basis.T
            assert log_normal(phi, [v * (np.eye(2) + other) for v in variance]) <= loglik[rank]
    assert abs(line @ vectors[:, 0]) == pytest.approx(1.0)
    assert BIC_PARAMETERS == (0, 2, 3)


@pytest.mark.parametrize("n", [2, 3, 5, 10, 30, 300])
def test_boundary_zero_against_one_axis(n):
    # Points on one line at radius a: lambda_1 = a^2 / sigma, lambda_2 = 0, so 1 axis wins
    # over 0 exactly when n g(lambda_1) > 2 ln n, and always beats 2 (g(0) = 0).
    boundary = np.sqrt(SIGMA * crossing(2 * np.log(n) / n))  # per-point |phi| at the boundary
    line = np.array([np.cos(0.4), np.sin(0.4)])
    assert choose(np.outer(np.full(n, boundary * 0.99), line)) == 0
    assert choose(np.outer(np.full(n, boundary * 1.01), line)) == 1


@pytest.mark.parametrize("n", [2, 4, 10, 30, 300])
def test_boundary_one_against_two_axes(n):
    # Points far along x (R) with +-b across: the eigen-directions are x and y,
    # lambda_2 = b^2 / sigma; 2 axes win exactly when n g(lambda_2) > ln n.
    radius = 0.6
    boundary = np.sqrt(SIGMA * crossing(np.log(n) / n))
    signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    for scale, expected in [(0.99, 1), (1.01, 2)]:
        phi = np.stack([np.full(n, radius), signs * boundary * scale], axis=1)
        assert choose(phi) == expected


def test_across_scatter_within_the_error_never_buys_a_second_axis():
    # lambda_2 <= 1 (the across-line mean square within sigma) gains nothing at any n,
    # where the paper's literal sums gave 2 axes once n b^2 / sigma > ln n.
    radius, across = 0.6, np.sqrt(0.9 * SIGMA)
    for n in (8, 64, 4096):
        signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
        phi = np.stack([np.full(n, radius), signs * across], axis=1)
        assert choose(phi) == 1
        assert n * across**2 / SIGMA > np.log(n)  # the old rule: 2 axes


@pytest.mark.parametrize("n", [2, 4, 10, 30, 300])
def test_boundary_zero_against_two_axes(n):
    # Isotropic points at radius a: lambda_1 = lambda_2 = a^2 / (2 sigma). 2 axes beat 0
    # exactly when 2 n g(lambda) > 3 ln n; 1 axis never wins (it needs n g > 2 ln n, and
    # then 2 axes beat it, n g > ln n).
    boundary = np.sqrt(2 * SIGMA * crossing(1.5 * np.log(n) / n))
    angles = np.arange(n) * 2 * np.pi / n if n > 2 else np.array([0.0, np.pi / 2])
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    assert choose(0.99 * boundary * directions) == 0
    assert choose(1.01 * boundary * directions) == 2


def test_single_demonstration_prefers_fewer_axes_on_ties():
    # n = 1: ln n = 0, no penalty; a point beyond the error (|phi|^2 > sigma) gets a spread
    # along its line, nothing across it, so 1 axis ties with 2 and wins the tie; a point
    # within the error gains nothing.
    assert choose([[0.3, 0.1]]) == 1
    assert choose([[0.1, 0.1]]) == 0
    assert choose([[0.0, 0.0]]) == 0


@seed(9)
@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.01, 0.1)), min_size=1, max_size=40
    ),
    st.floats(0.0, 2 * np.pi),
)
def test_the_choice_is_the_closed_form_and_turns_with_the_points(rows, turn):
    # Axis 1 when n g(lambda_1) > 2 ln n, axis 2 when also n g(lambda_2) > ln n, or 2 over
    # 0 when n (g1 + g2) > 3 ln n; rotating every point rotates the line, not the scores.
    data = np.array(rows, dtype=float)
    phi, variance = data[:, :2], data[:, 2]
    n = len(phi)
    bic, _, line = bic_scores(phi, variance)
    scaled = phi / np.sqrt(variance)[:, None]
    lam = np.clip(np.linalg.eigvalsh(scaled.T @ scaled / n)[::-1], 0.0, None)
    g = np.where(lam > 1, lam - 1 - np.log(np.maximum(lam, 1.0)), 0.0)
    gain = np.array([0.0, n * g[0], n * (g[0] + g[1])])
    margins = gain - np.array(BIC_PARAMETERS) * np.log(n)
    assume(np.all(np.abs(margins[:, None] - margins[None, :]) + np.eye(3) > 1e-6))  # no ties
    assert int(np.argmin(bic)) == int(np.argmax(margins))
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    turned_bic, _, turned_line = bic_scores(phi @ rotation.T, variance)
    np.testing.assert_allclose(turned_bic, bic, rtol=1e-7, atol=1e-7)
    assert (
        abs(turned_line @ (rotation @ line)) == pytest.approx(1.0, abs=1e-6)
        or lam[0] - lam[1] < 1e-6
    )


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
    # Motions leaning 40 degrees from it towards four azimuths: deflections all round.
    azimuth = np.radians([10.0, 100.0, 200.0, 290.0])
    theta = np.radians(40.0) * np.stack([np.cos(azimuth), np.sin(azimuth)], axis=1)
    means = angles_to_vectors(theta) @ rotation_to_z(direction)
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
    # A person's error across the wall (+-12 deg) scattered the old Alg. 4 into 2 axes;
    # the contact explains none of it.
    windows = [slide(50.0, 90.0, across_deg=12.0 * (-1) ** i) for i in range(n)]
    means = np.array([w[0] for w in windows])
    psi, spread = deflections(windows, np.arange(n))
    model = fit_compliance(means, DOWN, SIGMA, psi_rad=psi, spread_rad=spread)
    assert model.n_axes == 1
    line = model.psi_rad @ [-model.line_rad[1], model.line_rad[0]]
    np.testing.assert_allclose(line, 0.0, atol=1e-9)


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
    # sigma + (r s)^2: lambda_2 = r^2 sin^2(delta/2) / var, and 2 axes beat 1 exactly when
    # n g(lambda_2) > ln n.
    radius, spread = 0.7, 0.3
    variance = SIGMA + (radius * spread) ** 2
    boundary = np.arcsin(np.sqrt(variance * crossing(np.log(n) / n)) / radius)
    for scale, expected in [(0.99, 1), (1.01, 2)]:
        half = boundary * scale
        signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
        phi = radius * np.stack([np.full(n, np.cos(half)), signs * np.sin(half)], axis=1)
        bic = bic_scores(phi, np.full(n, variance))[0]
        assert int(np.argmin(bic)) == expected


def wall_with_sensor_scatter(n, rng, windows_per_demo=5):
    """``n`` demonstrations sliding down a wall facing +y, each force read as the human
    teacher's sensor reads it (pipeline/synthetic/person.py): a bias of 0.3 N (standard
    deviation per axis) and a gravity-compensation residual uniform in +-0.5 N along z,
    constant over a demonstration, and 0.2 N of drift per window. The push is 3-12 N, the
    lean 35-55 degrees and the error across the wall's plane normal with sigma = 0.03
    rad^2 (about 10 degrees)."""
    windows, owner = [], []
    for j in range(n):
        lean, push_n = rng.uniform(35.0, 55.0), rng.uniform(3.0, 12.0)
        across = np.degrees(rng.normal(0.0, np.sqrt(SIGMA)))
        bias_n = rng.normal(0.0, 0.3, 3) + np.array([0.0, 0.0, rng.uniform(-0.5, 0.5)])
        for _ in range(windows_per_demo):
            motion, force = slide(lean, 90.0, across_deg=across, normal_n=push_n)
            windows.append((motion, force + bias_n + rng.normal(0.0, 0.2, 3)))
            owner.append(j)
    return windows, np.array(owner)


@pytest.mark.parametrize("n", [8, 64, 512])
def test_a_wall_with_the_sensors_scatter_keeps_one_axis_as_n_grows(n):
    # The residual turns each force's line by up to 0.5 N / 3 N, so the points scatter
    # across the wall's line. The paper's literal models (1 axis: S1 = sum d^2 / var,
    # 2 axes: error 0) pay O(1) per point for it against one ln n and chose 2 axes at
    # large n; the marginal spread across the line stays within the error (lambda_2 < 1).
    rng = np.random.default_rng(n)
    windows, owner = wall_with_sensor_scatter(n, rng)
    psi, spread = deflections(windows, owner)
    motion = np.array([w[0] for w in windows])
    means = np.array([motion[owner == j].mean(axis=0) for j in range(n)])
    model = fit_compliance(means, DOWN, SIGMA, psi_rad=psi, spread_rad=spread)
    assert model.n_axes == 1
    assert abs(model.axes[0] @ [0.0, 1.0, 0.0]) > 0.99
    variance = SIGMA + (np.linalg.norm(psi, axis=1) * spread) ** 2
    across = psi @ [-model.line_rad[1], model.line_rad[0]]
    s1 = float(np.sum(across**2 / variance))
    if n == 512:
        assert s1 > np.log(n)  # the paper's literal rule: 2 axes
