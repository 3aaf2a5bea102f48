"""Rotational compliant axes when there is no desired angular direction (the orientation held).

docs/algorithm.md#rotational-compliant-axes. With a desired angular direction the axes are
chosen as the translational ones (:func:`pipeline.compliance.fit_compliance` on the turns'
axes). Without one, every turn is away from the held orientation, and the paper's
assumption says what of it calls for compliance: the part the contact explains. A contact
can turn the tool only along the torque it exerts, so a window's contact-explained turn is
``psi_w = max(0, theta_w . t_w) t_w`` (``theta_w`` its rotation vector, ``t_w`` the unit
torque about the reference point), and a demonstration's point is their sum ``psi_j``
(radians: the turn the contact gave it). Free-space windows explain nothing.

The models are subspaces through the origin of dimension ``k`` = 0, 1, 2, 3 (no axis, one,
a plane of two, all three), fitted to the points in weighted total least squares; the
error of a point is its distance to the subspace, isotropic 3-D normal with variance
``var_j = hold_sigma + (|psi_j| s_j)^2`` (``s_j`` the angle the torque residual can turn
its torque by, as for forces), and ``BIC = k ln n - 2 ln L``. In two dimensions
:func:`subspace_bic` is the paper's literal 2-D models (tested).

These are *not* the marginal random-effect models the translational axes use
(:mod:`pipeline.compliance`), on purpose for now. Those give an axis only to a direction
whose contact-explained turns have a mean square above the error variance (``lambda > 1``
in units of ``var_j``), and with ``k`` = 0, 3, 5, 6 in 3-D. A held tool's contact turns
are a few degrees, of the order of ``hold_sigma`` = 0.0076 rad^2 (5 degrees of drift):
the real peg recordings turn 2.9-3.9 degrees and the MuJoCo peg 4.8-9.8 (``lambda``
0.3-0.6, and 3.1 on the tilted plate, where ``n g = 1.9`` falls short of the 3-parameter
penalty ``3 ln 2 = 2.1``), so the marginal models hold every one of them stiff, where the
contact did turn the tool. The consistency problem
they cure needs many demonstrations, and a held orientation is learned from 1-4. Moving
this rule over needs ``hold_sigma`` measured as the drift of a held tool rather than
chosen; until then the literal models stay, with their known bias towards more axes
as ``n`` grows.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cprim.pipeline.rotation_windows import RotationWindows
from cprim.schemas.arrays import FloatArray


def subspace_bic(
    points: FloatArray, variance: float | FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """BIC and log-likelihood of the subspace models of dimension 0 .. D.

    Parameters
    ----------
    points
        Shape (n, D): one point per demonstration.
    variance
        The isotropic error's variance: one, or shape (n,) one per point.

    Returns
    -------
    bic, log_likelihood, basis
        Shapes (D + 1,), (D + 1,) and (D, D): ``basis[:, :k]`` spans the fitted
        ``k``-dimensional subspace (weighted principal directions, largest first; each
        column signed so that the points lie on its positive side on balance, the last
        one making a right-handed frame when D is 3).
    """
    n, dims = points.shape
    var = np.broadcast_to(np.asarray(variance, dtype=np.float64), (n,))
    scaled = points / np.sqrt(var)[:, None]
    values, vectors = np.linalg.eigh(scaled.T @ scaled)
    order = np.argsort(values)[::-1]
    values, basis = np.clip(values[order], 0.0, None), vectors[:, order]
    for column in range(dims):
        balance = float(np.sum(points @ basis[:, column]))
        if abs(balance) > 1e-12 and balance < 0.0:
            basis[:, column] *= -1.0
    if dims == 3 and np.linalg.det(basis) < 0.0:
        basis[:, 2] *= -1.0
    # The residual of the k-dimensional fit: the weighted energy outside the top k directions.
    residual = np.array([float(values[k:].sum()) for k in range(dims + 1)])
    log_likelihood = -0.5 * dims * np.sum(np.log(2.0 * np.pi * var)) - 0.5 * residual
    bic = np.arange(dims + 1, dtype=np.float64) * np.log(n) - 2.0 * log_likelihood
    return bic, log_likelihood, np.asarray(basis, dtype=np.float64)


def fewest_within(bic: FloatArray, relative: float = 1e-9) -> int:
    """The model with the fewest axes whose BIC is the minimum, up to rounding.

    Scores within ``relative`` (of the largest magnitude, at least 1) of the minimum are
    ties, and ties go to fewer axes: with one demonstration every subspace holding its
    point fits it exactly, and the residuals differ only by rounding.
    """
    scale = max(1.0, float(np.max(np.abs(bic))))
    return int(np.flatnonzero(bic <= float(np.min(bic)) + relative * scale)[0])


def contact_turns(
    windows: Sequence[RotationWindows], residual_nm: float
) -> tuple[FloatArray, FloatArray]:
    """Each demonstration's contact-explained turn ``psi_j`` and the spread of its line.

    Parameters
    ----------
    windows
        The rotation windows of each demonstration.
    residual_nm
        Torque the sensor may be off by, N m: it turns the torque's direction by up to
        ``residual_nm / |tau|`` radians.

    Returns
    -------
    psi_rad, spread_rad
        Shapes (n, 3) and (n,): the summed contact-explained rotation vector (radians,
        base frame; ``0`` without contact) and ``min(1, residual / mean |tau|)`` over
        the windows that explain some turn (``0`` without).
    """
    psi = np.zeros((len(windows), 3))
    spread = np.zeros(len(windows))
    for j, w in enumerate(windows):
        contact = ~w.free_space | w.contact_driven
        norm = np.linalg.norm(w.torque_nm, axis=1)
        pushes = contact & (norm > 1e-12)
        if not pushes.any():
            continue
        unit = w.torque_nm[pushes] / norm[pushes, None]
        reach = np.maximum(np.einsum("ij,ij->i", w.rotation_vector_rad[pushes], unit), 0.0)
        psi[j] = (reach[:, None] * unit).sum(axis=0)
        explains = reach > 0.0
        if explains.any():
            spread[j] = min(1.0, residual_nm / max(float(norm[pushes][explains].mean()), 1e-12))
    return psi, spread


def hold_compliance(
    psi_rad: FloatArray, spread_rad: FloatArray, hold_sigma_rad2: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Choose 0-3 rotational compliant axes for a held orientation.

    Returns
    -------
    axes, bic, log_likelihood
        Shapes (k, 3), (4,), (4,): the chosen axes (orthonormal, base frame) and the
        scores of the 0-, 1-, 2- and 3-axis models. Ties go to fewer axes.
    """
    variance = hold_sigma_rad2 + (np.linalg.norm(psi_rad, axis=1) * spread_rad) ** 2
    bic, log_likelihood, basis = subspace_bic(psi_rad, variance)
    n_axes = fewest_within(bic)
    return np.asarray(basis[:, :n_axes].T, dtype=np.float64), bic, log_likelihood
