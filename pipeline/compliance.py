"""The number of compliant axes and their directions (Alg. 4, DESIGN step 6).

Each demonstration's mean motion direction is seen from the learned direction: rotated so
that the direction is +z and projected (Alg. 2) to a point ``phi_j``. Motion away from the
desired direction must come from compliance, so:

- 0 axes: the error of ``phi_j`` is ``phi_j`` itself;
- 1 axis: a line through the origin (total least squares); the error is the distance to it;
- 2 axes: any motion is explained; the error is 0.

Errors are isotropic 2-D normal with variance ``sigma`` (rad^2), and
``BIC = k ln n - 2 ln L`` with ``n`` demonstrations. The paper does not state ``k``; here
``k`` is the number of axis parameters, 0, 1 or 2. With the common ``-n ln(2 pi sigma)``
dropped, the decision compares ``S0 = sum |phi|^2``, ``S1 = sum d^2`` (distances to the line)
and 0: 1 axis beats 0 when ``S0 - S1 > sigma ln n``, 2 beat 1 when ``S1 > sigma ln n`` and 2
beat 0 when ``S0 > 2 sigma ln n``. Ties go to the model with fewer axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pipeline.geometry import rotation_to_z, vectors_to_angles
from schemas.arrays import FloatArray

#: k of the 0-, 1- and 2-axis models in BIC.
BIC_PARAMETERS = (0, 1, 2)


@dataclass(frozen=True)
class ComplianceModel:
    """The chosen model and the figures behind it.

    Attributes
    ----------
    axes
        Shape (n_axes, 3): unit compliant axes in the base frame, orthogonal to the direction.
    phi_rad
        Shape (n, 2): each demonstration's mean direction in the compliance plane, radians.
    used
        Shape (n,), bool: the demonstrations the models were fitted to.
    line_rad
        Shape (2,): unit direction ``u`` of the fitted line in that plane.
    bic, log_likelihood
        Shape (3,) each: models with 0, 1 and 2 axes.
    """

    axes: FloatArray
    phi_rad: FloatArray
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


def bic_scores(phi_rad: FloatArray, sigma_rad2: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """BIC and log-likelihood of the 0-, 1- and 2-axis models (eqs. 4-5).

    Parameters
    ----------
    phi_rad
        Shape (n, 2): per-demonstration points.
    sigma_rad2
        Variance of the isotropic human error, rad^2.

    Returns
    -------
    bic, log_likelihood, line
        Shapes (3,), (3,) and (2,): the line is the fitted 1-axis direction ``u``.
    """
    n = len(phi_rad)
    line = fit_line(phi_rad)
    across = np.array([-line[1], line[0]])
    squared = np.array([np.sum(phi_rad**2), np.sum((phi_rad @ across) ** 2), 0.0], dtype=np.float64)
    log_likelihood = -n * np.log(2.0 * np.pi * sigma_rad2) - squared / (2.0 * sigma_rad2)
    bic = np.asarray(BIC_PARAMETERS, dtype=np.float64) * np.log(n) - 2.0 * log_likelihood
    return bic, log_likelihood, line


def fit_compliance(
    mean_directions: FloatArray,
    direction: FloatArray,
    sigma_rad2: float,
    used: npt.NDArray[np.bool_] | None = None,
) -> ComplianceModel:
    """Choose 0, 1 or 2 compliant axes for ``direction`` (Alg. 4).

    Parameters
    ----------
    mean_directions
        Shape (n, 3): unit mean motion direction of each demonstration, base frame.
    direction
        Shape (3,): the learned desired direction, base frame.
    sigma_rad2
        Variance of the human error, rad^2.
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
    bic, log_likelihood, line = bic_scores(phi[used], sigma_rad2)
    n_axes = int(np.argmin(bic))
    first = to_z.T @ np.array([line[0], line[1], 0.0])
    axes = np.stack([first, np.cross(direction, first)])[:n_axes]
    return ComplianceModel(
        axes=axes, phi_rad=phi, used=used, line_rad=line, bic=bic, log_likelihood=log_likelihood
    )
