"""The number of compliant axes and their directions (Alg. 4, docs/algorithm.md#compliant-axes).

The paper's assumption: motion away from the desired direction is caused by contact, and
calls for compliance. Alg. 4 as printed takes *all* of each demonstration's deviation from
the learned direction as caused by contact; under a person's teaching error (sigma = 0.03
rad^2, about 10 degrees) that reads human error as compliance: two free-space motions 12
degrees apart already choose a compliant axis. The rule here uses the evidence Alg. 4 ignores, the
contact force: **a contact can deflect the motion only along the force it exerts**.

Seen from the learned direction ``d`` (rotated to +z and projected, Alg. 2), a window's
motion is a point ``delta_w`` of the compliance plane. Sliding on a surface with outward
normal ``n`` turns the push away from the surface, along ``n``'s sideways part (across
``d``). The measured force is ``F = N n - mu N v``: its part across the motion ``v`` is the
normal force ``N n`` (friction only slows the tool, along ``v``), and the sideways part
``f_w`` of that normal force, in the same plane, marks the line contact can deflect along.
So the part of the deflection contact explains is
``psi_w = max(0, delta_w . f_w / |f_w|) f_w / |f_w|``: along the force, and away from the
surface (a passive contact pushes, it never pulls). The rest, across the force, is the
teacher's error. A window without contact (free space: a force below ``contact_force_n``,
indistinguishable from the sensor's residual, see :class:`schemas.params.LearningParams`)
explains nothing: ``psi_w = 0``. Each demonstration's point ``psi_j`` is the mean of
``psi_w`` over its contact windows (``0`` if it has none).

The sensor's residual, at most ``rho`` = 1 N (twice
:attr:`schemas.LearningParams.force_residual_n`, half ``contact_force_n``: the threshold's
own justification) turns the measured force, and so ``psi_j``'s line, by up to
``s_j = rho / |f_j|`` radians (``|f_j|`` the mean sideways normal force): ``psi_j`` may lie
off a line it truly belongs to by ``|psi_j| s_j``. Its variance is therefore
``sigma + (|psi_j| s_j)^2`` instead of the paper's ``sigma``.

The paper's models are then applied to ``psi_j`` instead of ``phi_j`` (``phi_j``, the
projected mean motion, is kept for the evidence and the figures), as **random effects**:
how far contact deflected demonstration ``j`` is not a parameter of its own, it is drawn
from a distribution whose covariance the model fits once for all demonstrations. In each
point's own units (``z_j = psi_j / sqrt(var_j)``, ``var_j`` the variance above, rad^2):

- 0 axes: ``z_j ~ N(0, I)``, the deflections are the teacher's error;
- 1 axis: ``z_j ~ N(0, I + t u u^T)``: a random deflection along one line ``u`` (the
  weighted total-least-squares line through the origin) with a fitted spread ``t >= 0``;
- 2 axes: ``z_j ~ N(0, I + T)``, ``T`` any 2x2 positive semi-definite spread.

The number of compliant axes is the rank of the spread; ``k``, its free parameters, is
0, 2 (``u`` and ``t``) and 3 (``T``): in ``D`` dimensions a rank-``r`` spread has
``r D - r (r - 1) / 2`` (:func:`spread_parameters`). ``BIC = k ln n - 2 ln L`` with the
marginal likelihood ``L`` and ``n`` demonstrations.

Why not the paper's models: fitted literally (1 axis: each point's position along the
line free; 2 axes: every point explained, error 0) each point brings its own parameter,
and the penalty ``k ln n`` does not count them (the Neyman-Scott problem). Any real
scatter across a wall's line then adds ``O(1)`` per point to the 1-axis misfit
``S1 = sum d_j^2 / var_j`` while 2 axes cost one ``ln n``: with enough demonstrations 2
axes always won (a wall's 64 demonstrations did). Counting the per-point magnitudes in
``k`` instead charges ``ln n`` for each and rejects a funnel. The marginal model has a
fixed number of parameters, so BIC is consistent in ``n``.

Closed form. Let ``lambda_1 >= lambda_2`` be the eigenvalues of ``M = (1/n) sum z_j
z_j^T`` (the weighted second moment; ``n lambda_1 = S0 - S1`` and ``n lambda_2 = S1`` of
the paper's sums) with eigenvectors ``e_i``. The spread's maximum-likelihood fit of rank
``r`` is ``T = sum_{i <= r} max(0, lambda_i - 1) e_i e_i^T`` (probabilistic PCA with the
noise known), and each direction given a spread gains

    2 ln L_r - 2 ln L_(r-1) = n g(lambda_r),   g(x) = x - 1 - ln x for x > 1, else 0.

So 1 axis beats 0 when ``n g(lambda_1) > 2 ln n``, 2 beat 1 when ``n g(lambda_2) >
ln n``, 2 beat 0 when ``n (g(lambda_1) + g(lambda_2)) > 3 ln n``; ties go to fewer axes.
As ``n`` grows the thresholds per point, ``2 ln n / n`` and ``ln n / n``, go to 0: a
direction gets compliance exactly when its deflections' mean square exceeds the error
variance (``lambda > 1``), and a wall's across-line scatter within the error
(``lambda_2 <= 1``) never buys a second axis at any ``n``. With equal variances this is
exact; with unequal ones the spread is expressed in each point's units (it makes the fit
closed-form; ``var_j`` differs between points only by the line-spread term).

What follows:

- free space (no window with sideways contact, ``psi = 0``) always gives 0 axes, however
  much the motions scatter;
- contacts that all push along one line (a wall; the two walls of a groove, whose sideways
  normals are opposite) give at most 1 axis: the points lie on the line, ``lambda_2`` ~ 0;
- 2 axes need contacts pushing along two different lines (two sides of a funnel) with
  deflections across the line larger than the error (``lambda_2 > 1`` and
  ``n g(lambda_2) > ln n``); lines that differ by no more than the sensor can turn them
  count as one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.pipeline.geometry import rotation_to_z, vectors_to_angles
from cprim.schemas.arrays import FloatArray, IntArray


def spread_parameters(rank: int, dims: int) -> int:
    """Free parameters of a rank-``rank`` positive semi-definite ``dims x dims`` spread.

    ``rank`` orthonormal directions (``rank dims - rank (rank + 1) / 2`` angles) and a
    spread along each (``rank``): ``rank dims - rank (rank - 1) / 2``.
    """
    return rank * dims - rank * (rank - 1) // 2


#: k of the 0-, 1- and 2-axis models in BIC (the spread's free parameters).
BIC_PARAMETERS = tuple(spread_parameters(rank, 2) for rank in range(3))


def spread_gain(eigenvalue: FloatArray) -> FloatArray:
    """Per-point gain ``g(x) = x - 1 - ln x`` (``x > 1``, else 0) of a fitted spread.

    ``n g(lambda)`` is what ``2 ln L`` gains when a direction whose weighted mean square
    is ``lambda`` (in units of the error variance) gets its spread ``lambda - 1``.
    """
    x = np.asarray(eigenvalue, dtype=np.float64)
    safe = np.maximum(x, 1.0)
    gain: FloatArray = np.where(x > 1.0, safe - 1.0 - np.log(safe), 0.0)
    return gain


def random_effect_scores(
    points: FloatArray, variance: float | FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """BIC and marginal log-likelihood of the rank-0 .. D random-effect models.

    Parameters
    ----------
    points
        Shape (n, D): one point per demonstration, radians.
    variance
        The isotropic error's variance, rad^2: one, or shape (n,) one per point.

    Returns
    -------
    bic, log_likelihood, eigenvalues, vectors
        Shapes (D + 1,), (D + 1,), (D,) and (D, D): the scores of the spreads of rank 0 ..
        D, the eigenvalues ``lambda_i`` of the weighted second moment (largest first) and
        its eigenvectors (columns, same order, signs as numpy gives them).
    """
    n, dims = points.shape
    var = np.broadcast_to(np.asarray(variance, dtype=np.float64), (n,))
    scaled = points / np.sqrt(var)[:, None]
    values, vectors = np.linalg.eigh(scaled.T @ scaled / n)
    order = np.argsort(values)[::-1]
    values, vectors = np.clip(values[order], 0.0, None), vectors[:, order]
    gained = np.concatenate([[0.0], np.cumsum(n * spread_gain(values))])
    base = -0.5 * dims * float(np.sum(np.log(2.0 * np.pi * var))) - 0.5 * n * float(values.sum())
    log_likelihood: FloatArray = base + 0.5 * gained
    k = np.array([spread_parameters(rank, dims) for rank in range(dims + 1)], dtype=np.float64)
    bic: FloatArray = k * np.log(n) - 2.0 * log_likelihood
    return bic, log_likelihood, values, np.asarray(vectors, dtype=np.float64)


@dataclass(frozen=True)
class ComplianceModel:
    """The chosen model and the figures behind it.

    Attributes
    ----------
    axes
        Shape (n_axes, 3): unit compliant axes in the base frame, orthogonal to the direction.
    phi_rad
        Shape (n, 2): each demonstration's mean direction in the compliance plane, radians.
    psi_rad
        Shape (n, 2): the part of it contact explains (the points the models are fitted to).
    used
        Shape (n,), bool: the demonstrations the models were fitted to.
    line_rad
        Shape (2,): unit direction ``u`` of the fitted line in that plane.
    bic, log_likelihood
        Shape (3,) each: models with 0, 1 and 2 axes.
    """

    axes: FloatArray
    phi_rad: FloatArray
    psi_rad: FloatArray
    used: npt.NDArray[np.bool_]
    line_rad: FloatArray
    bic: FloatArray
    log_likelihood: FloatArray

    @property
    def n_axes(self) -> int:
        """Number of compliant axes chosen."""
        return int(self.axes.shape[0])


def fit_line(phi_rad: FloatArray) -> FloatArray:
    """Unit direction (2,) of the total-least-squares line through the origin and ``phi``.

    The sign makes the points lie on the positive side on balance (then the first
    non-zero component positive), so the result does not depend on point order.
    """
    scatter = phi_rad.T @ phi_rad
    _, vectors = np.linalg.eigh(scatter)
    line: FloatArray = vectors[:, -1]
    balance = float(np.sum(phi_rad @ line))
    if abs(balance) > 1e-12:
        signed: FloatArray = line * np.sign(balance)
        return signed
    first = line[np.flatnonzero(np.abs(line) > 1e-12)[0]]
    return line if first > 0 else -line


def bic_scores(
    phi_rad: FloatArray, sigma_rad2: float | FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """BIC and marginal log-likelihood of the 0-, 1- and 2-axis models (module docstring).

    Parameters
    ----------
    phi_rad
        Shape (n, 2): per-demonstration points.
    sigma_rad2
        Variance of the isotropic error, rad^2: one for every point (the paper's), or
        shape (n,), one per point. The line is then fitted with weights ``1 / sigma``.

    Returns
    -------
    bic, log_likelihood, line
        Shapes (3,), (3,) and (2,): the line is the fitted 1-axis direction ``u``.
    """
    n = len(phi_rad)
    variance = np.broadcast_to(np.asarray(sigma_rad2, dtype=np.float64), (n,))
    bic, log_likelihood, _, _ = random_effect_scores(phi_rad, variance)
    line = fit_line(phi_rad / np.sqrt(variance)[:, None])
    return bic, log_likelihood, line


def contact_deflections(
    direction: FloatArray,
    window_direction: FloatArray,
    window_force_n: FloatArray,
    *,
    contact: npt.NDArray[np.bool_],
    owner: IntArray,
    count: int,
    residual_n: float,
) -> tuple[FloatArray, FloatArray]:
    """Each demonstration's contact-explained deflection ``psi_j`` and its line's spread.

    Parameters
    ----------
    direction
        Shape (3,): the learned desired direction, base frame.
    window_direction
        Shape (W, 3): unit motion direction of each window, base frame.
    window_force_n
        Shape (W, 3): mean measured force of each window, newtons, base frame.
    contact
        Shape (W,), bool: windows in contact (not free space).
    owner
        Shape (W,), int: the demonstration of each window, ``0 .. count - 1``.
    count
        Number of demonstrations.
    residual_n
        Force the sensor may be off by after compensation, newtons: it turns the normal
        force's direction by up to ``residual_n / |f_j|`` radians.

    Returns
    -------
    psi_rad, spread_rad
        Shapes (count, 2) and (count,): the mean contact-explained deflection of each
        demonstration in the compliance plane (``0`` without contact), and the angular
        uncertainty of its line, ``min(1, residual_n / mean |f_j|)`` (``0`` without
        contact), radians.
    """
    to_z = rotation_to_z(direction)
    delta = vectors_to_angles(window_direction @ to_z.T)
    # The normal force: the part of the force across the motion (friction acts along it).
    along = np.einsum("ij,ij->i", window_force_n, window_direction)
    normal_n = window_force_n - along[:, None] * window_direction
    side = (normal_n @ to_z.T)[:, :2]
    side_n = np.linalg.norm(side, axis=1)
    pushes = contact & (side_n > 1e-9)
    unit = side[pushes] / side_n[pushes, None]
    # A passive contact pushes the tool away from the surface, never into it.
    reach = np.maximum(np.einsum("ij,ij->i", delta[pushes], unit), 0.0)
    psi_w = np.zeros_like(delta)
    psi_w[pushes] = reach[:, None] * unit

    def per_demo(values: FloatArray) -> FloatArray:
        total = np.bincount(owner[pushes], weights=values, minlength=count)
        return np.asarray(total, dtype=np.float64)

    pushing = per_demo(np.ones(int(pushes.sum())))
    psi: FloatArray = np.stack([per_demo(psi_w[pushes, axis]) for axis in range(2)], axis=1)
    psi /= np.maximum(pushing, 1.0)[:, None]
    mean_side_n = per_demo(side_n[pushes]) / np.maximum(pushing, 1.0)
    spread: FloatArray = np.where(
        pushing > 0, np.minimum(1.0, residual_n / np.maximum(mean_side_n, 1e-12)), 0.0
    )
    return psi, spread


def fit_compliance(
    mean_directions: FloatArray,
    direction: FloatArray,
    sigma_rad2: float,
    *,
    psi_rad: FloatArray,
    spread_rad: FloatArray,
    used: npt.NDArray[np.bool_] | None = None,
) -> ComplianceModel:
    """Choose 0, 1 or 2 compliant axes for ``direction`` (Alg. 4 on ``psi``).

    Parameters
    ----------
    mean_directions
        Shape (n, 3): unit mean motion direction of each demonstration, base frame (their
        projections ``phi`` are kept for the evidence).
    direction
        Shape (3,): the learned desired direction, base frame.
    sigma_rad2
        Variance of the human error, rad^2.
    psi_rad, spread_rad
        Shapes (n, 2) and (n,): each demonstration's contact-explained deflection and the
        angular uncertainty of its line (:func:`contact_deflections`). A point's variance
        is ``sigma + (|psi_j| spread_j)^2``: the teacher's error plus how far the point may
        lie off its line because the sensor turned the force.
    used
        Shape (n,), bool: the demonstrations the direction was learned from (Alg. 4 uses
        those only); all by default. At least one.

    Returns
    -------
    ComplianceModel
        With one axis: the line's direction lifted to 3-D (perpendicular to ``direction``).
        With two: that lifted line and ``direction x`` it, a right-handed orthonormal pair
        that rotates with the data.
    """
    to_z = rotation_to_z(direction)
    phi = vectors_to_angles(mean_directions @ to_z.T)
    used = np.ones(len(phi), dtype=bool) if used is None else used
    variance = sigma_rad2 + (np.linalg.norm(psi_rad, axis=1) * spread_rad) ** 2
    bic, log_likelihood, line = bic_scores(psi_rad[used], variance[used])
    n_axes = int(np.argmin(bic))
    first = to_z.T @ np.array([line[0], line[1], 0.0])
    axes = np.stack([first, np.cross(direction, first)])[:n_axes]
    return ComplianceModel(
        axes=axes,
        phi_rad=phi,
        psi_rad=psi_rad,
        used=used,
        line_rad=line,
        bic=bic,
        log_likelihood=log_likelihood,
    )
