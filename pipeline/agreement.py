"""The direction inside Phi that the demonstrations agree on best.

In words, and why: docs/algorithm.md#the-chosen-direction.

Phi (Alg. 1) is the set of desired directions that every inlier window admits within the
human error alpha. The paper takes its Chebyshev centre. That centre is set by Phi's
*extreme* constraints: with a person's error (a bias of 5-10 degrees per demonstration, a
wander of 8-12 degrees) it is the midrange of the demonstrations' offsets, which does not
average down with more demonstrations, and one wandering window moves it.

Each window's evidence without the widening is a set ``S_w`` of directions that explain it
exactly: in contact, the great-circle arc from the motion ``v_a`` to the push ``-F_m``
(every push between them slides the tool along ``v_a``); in free space, ``v_a`` itself.
A person's error moves the intended direction off ``S_w``, by an error that is the same
within a demonstration (the bias) and random between them. So the direction chosen here
is the one nearest to all ``S_w`` in the least-squares sense, each demonstration weighing
the same::

    J(x) = sum_j (1 / W_j) sum_{w in j} dist(x, S_w)^2,

with ``dist`` the angle, minimised over Phi shrunk by half its Chebyshev radius (so the
chosen direction keeps a margin of at least half the best one). Where ``J`` is flat
(directions no window constrains beyond alpha: along a groove's two walls, the arcs overlap
over tens of degrees) the Chebyshev centre decides, through a term of weight 1: it counts
as one observation, as one demonstration does. A sliding demonstration cannot show the
part of the push that lies in its own sliding plane (Coulomb friction fixes ``F_m``
whatever the push), so with two perpendicular funnel demonstrations each component of the
answer rests on one of them; more demonstrations, or a free-space approach, average it
down.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.optimize import LinearConstraint, minimize

from cprim.pipeline.direction import halfplanes
from cprim.pipeline.geometry import angles_to_vectors, normalize
from cprim.schemas.arrays import FloatArray, IntArray

Vector = np.ndarray[tuple[int], np.dtype[np.float64]]
#: Gauss-Newton iterations; the cost is nearly quadratic within Phi (a few degrees wide),
#: so 2-3 reach 1e-10 rad.
GAUSS_NEWTON_STEPS = 6


def _quadratic_in(
    gram: FloatArray, pull: FloatArray, start: FloatArray, inside: LinearConstraint
) -> FloatArray | None:
    """Minimise ``x G x / 2 + b x`` over the polygon ``inside`` (SLSQP), or ``None``."""

    def value(x: Vector) -> float:
        return float(0.5 * x @ gram @ x + pull @ x)

    def gradient(x: Vector) -> Vector:
        slope: Vector = gram @ x + pull
        return slope

    first: Vector = np.asarray(start, dtype=np.float64).reshape(2)
    result = minimize(value, first, jac=gradient, method="SLSQP", constraints=inside)
    return np.asarray(result.x, dtype=np.float64) if result.success else None


def agreed_direction(
    direction: FloatArray,
    force_n: FloatArray,
    free_space: npt.NDArray[np.bool_],
    owner: IntArray,
    *,
    projection_from_base: FloatArray,
    phi_rad: FloatArray,
    center_rad: FloatArray,
    margin_rad: float,
) -> FloatArray:
    """The point of Phi nearest, in least squares, to every inlier window's evidence.

    Parameters
    ----------
    direction
        Shape (W, 3): unit motion directions ``v_a`` of the inlier windows, base frame.
    force_n
        Shape (W, 3): their mean measured forces, newtons, base frame.
    free_space
        Shape (W,), bool: windows without contact.
    owner
        Shape (W,), int: the demonstration of each window.
    projection_from_base
        Shape (3, 3): rotation into the projection frame.
    phi_rad
        Shape (V, 2): counter-clockwise vertices of Phi, radians.
    center_rad, margin_rad
        Phi's Chebyshev centre (2,) and radius.

    Returns
    -------
    numpy.ndarray
        Shape (2,): the chosen point, angular coordinates of the projection frame, radians.
    """
    motion = direction @ projection_from_base.T
    contact = ~free_space
    push = -normalize(force_n[contact]) @ projection_from_base.T
    plane = np.cross(motion[contact], push)
    length = np.linalg.norm(plane, axis=1)
    contact[contact] = length > 1e-9  # force along the motion: a free-space window
    plane = plane[length > 1e-9] / length[length > 1e-9, None]
    # Each demonstration weighs as one observation: its windows share its bias.
    weight = np.sqrt(1.0 / np.bincount(owner).astype(np.float64)[owner])
    rows = np.vstack([weight[contact, None] * plane, np.zeros((0, 3))])
    free = ~contact

    def residuals(theta: FloatArray) -> FloatArray:
        point = angles_to_vectors(theta)
        across = rows @ point
        off = weight[free, None] * (point - motion[free])
        return np.concatenate([across, off.ravel(), theta - center_rad])

    def jacobian(theta: FloatArray) -> FloatArray:
        step = 1e-7
        columns = [
            (angles_to_vectors(theta + step * unit) - angles_to_vectors(theta - step * unit))
            / (2.0 * step)
            for unit in np.eye(2)
        ]
        tangent = np.stack(columns, axis=1)  # (3, 2): d point / d theta
        blocks = [rows @ tangent, np.kron(weight[free, None], tangent), np.eye(2)]
        return np.vstack(blocks)

    normals, offsets = halfplanes(phi_rad)
    shrunk = offsets + 0.5 * margin_rad
    inside = LinearConstraint(normals, lb=shrunk, ub=np.inf)
    theta: FloatArray = np.asarray(center_rad, dtype=np.float64)
    for _ in range(GAUSS_NEWTON_STEPS):
        # Gauss-Newton: the residuals linearised at theta, minimised over the shrunk Phi.
        r0, jac = residuals(theta), jacobian(theta)
        gram, pull = jac.T @ jac, jac.T @ (r0 - jac @ theta)
        unconstrained: FloatArray = np.asarray(np.linalg.solve(gram, -pull), dtype=np.float64)
        step_to: FloatArray
        if np.all(normals @ unconstrained >= shrunk):
            step_to = unconstrained
        else:
            solved = _quadratic_in(gram, pull, theta, inside)
            if solved is None:
                return center_rad.copy()
            step_to = solved
        if float(np.max(np.abs(step_to - theta))) < 1e-10:
            theta = step_to
            break
        theta = step_to
    if not np.all(normals @ theta - shrunk >= -1e-9):
        return center_rad.copy()
    return np.asarray(theta, dtype=np.float64)
