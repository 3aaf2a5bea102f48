"""The direction inside Phi that the demonstrations agree on best.

In words, and why: docs/algorithm.md#the-chosen-direction.

Phi (Alg. 1) is the set of desired directions that every inlier window admits within the
human error alpha. The paper takes its Chebyshev centre. That centre is set by Phi's
*extreme* constraints: with a person's error (a bias of 5-10 degrees per demonstration, a
wander of 8-12 degrees) it is the midrange of the demonstrations' offsets, which does not
average down with more demonstrations, and one wandering window moves it.

Each window's evidence without the widening is a set ``S_w`` of directions that explain it
exactly: in contact, the great circle through the motion ``v_a`` and the push ``-F_m``
(every push between them slides the tool along ``v_a``); in free space, ``v_a`` itself.
A person's error moves what the hand pushes for off the desired direction ``x`` by an
error that is the same within a demonstration (the bias) and random between them, plus a
wander from window to window. That is the model fitted here: demonstration ``j`` pushes
for ``u_j = x + b_j``, and::

    J(x, b) = sum_j [ sum_{w in j} dist(x + b_j, S_w)^2 + |b_j|^2 ]  +  |x - c|^2,

with ``dist`` the angle (in the projection frame's angular coordinates) and ``c`` Phi's
Chebyshev centre. The three terms are one window's error about its demonstration's
intention, one demonstration's error about the desired direction, and the centre's error
(the paper's estimate, counted as one more demonstration). The paper gives one variance
for a person's error (``sigma`` = 0.03 rad^2) and no split between the parts, so each term
is given that same variance, which then cancels: ``J`` has no constant to tune. (On the 128
human-teacher funnel pairs of ``bench.paper`` E1, seed 2017, a window variance from 1/14 to
7 times the demonstration variance gives medians of 5.46-5.86 degrees; equal, 5.71.)

Why each demonstration gets its own ``b_j``: a sliding demonstration cannot show the part
of the push inside its own sliding plane (Coulomb friction fixes ``F_m`` whatever the
push), so its contact windows pin ``u_j`` across that plane only; along it only its
free-space approach (the hand bringing the tool along the motion) speaks. Fitting one
direction to every window at once, the many contact windows of the *other* demonstration
outvote that approach, and with two perpendicular demonstrations each component of the
answer rests on one demonstration (the error of a single bias vector, not of the mean of
two). With ``b_j``, each demonstration first says what it shows of its own ``u_j``, with
its own precision, and ``x`` is their inverse-variance mean: a demonstration weighs at most
one (``|b_j|^2``), however many windows it has, and only in the directions it shows.

Eliminating ``b_j`` (a Gaussian marginal), each demonstration adds to the normal equations
of ``x`` its information ``A_j (A_j + I)^-1`` (``A_j = J_j^T J_j``, its windows' Gauss-Newton
information about ``u_j``), which is 0 in the directions it does not see. Where no
demonstration sees (along a groove's two walls, or one wall without an approach) the
centre decides. ``x`` is minimised by Gauss-Newton over Phi shrunk by half its Chebyshev
radius (so the chosen direction keeps a margin of at least half the best one), with SLSQP
when the unconstrained point lies outside.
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
#: Step of the central differences of the angular map (rad).
_STEP_RAD = 1e-7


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


def _tangents(theta: FloatArray) -> FloatArray:
    """Shape (W, 3, 2): d point / d theta of :func:`angles_to_vectors` at each ``theta`` (W, 2)."""
    columns = [
        (angles_to_vectors(theta + _STEP_RAD * unit) - angles_to_vectors(theta - _STEP_RAD * unit))
        / (2.0 * _STEP_RAD)
        for unit in np.eye(2)
    ]
    return np.stack(columns, axis=-1)


def _information(
    intentions: FloatArray,
    planes: FloatArray,
    plane_owner: IntArray,
    free_motion: FloatArray,
    free_owner: IntArray,
) -> tuple[FloatArray, FloatArray]:
    """Every demonstration's windows linearised at its intention ``u_j`` (rows of (D, 2)).

    Returns the information ``A_j = J_j^T J_j`` (D, 2, 2) and ``a_j = J_j^T (J_j u_j - r_j)``
    (D, 2): demonstration ``j``'s windows cost ``|J_j u - (J_j u_j - r_j)|^2`` near ``u_j``,
    ``r_j`` their residuals (the sines to the contact windows' great circles, the chords to
    the free windows' motions).
    """
    info = np.zeros((len(intentions), 2, 2))
    target = np.zeros((len(intentions), 2))
    at = intentions[plane_owner]
    rows = np.einsum("wk,wki->wi", planes, _tangents(at))  # (Wc, 2)
    residual = np.einsum("wk,wk->w", planes, angles_to_vectors(at))
    np.add.at(info, plane_owner, rows[:, :, None] * rows[:, None, :])
    np.add.at(target, plane_owner, rows * (np.einsum("wi,wi->w", rows, at) - residual)[:, None])
    at = intentions[free_owner]
    jacobian = _tangents(at)  # (Wf, 3, 2)
    residual_f = angles_to_vectors(at) - free_motion
    np.add.at(info, free_owner, np.einsum("wki,wkj->wij", jacobian, jacobian))
    aim = np.einsum("wki,wi->wk", jacobian, at) - residual_f
    np.add.at(target, free_owner, np.einsum("wki,wk->wi", jacobian, aim))
    return info, target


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
    """The point of Phi that best explains every demonstration's intention (module doc).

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
    _, demo = np.unique(owner, return_inverse=True)  # demonstrations 0 .. D-1
    demo = demo.reshape(-1)
    plane_owner, free_owner = demo[contact], demo[~contact]
    free_motion = motion[~contact]
    center: FloatArray = np.asarray(center_rad, dtype=np.float64)
    normals, offsets = halfplanes(phi_rad)
    shrunk = offsets + 0.5 * margin_rad
    inside = LinearConstraint(normals, lb=shrunk, ub=np.inf)
    identity = np.eye(2)
    theta = center.copy()
    intentions = np.tile(center, (int(demo.max()) + 1, 1))  # u_j = x + b_j
    for _ in range(GAUSS_NEWTON_STEPS):
        info, target = _information(intentions, plane, plane_owner, free_motion, free_owner)
        # b_j eliminated: u_j = (A_j + I)^-1 (a_j + x); x sees I - (A_j + I)^-1 of each.
        inverse = np.linalg.inv(info + identity)
        gram = identity + np.sum(identity - inverse, axis=0)  # with the centre's |x - c|^2
        pull = -center - np.einsum("jik,jk->i", inverse, target)
        unconstrained: FloatArray = np.asarray(np.linalg.solve(gram, -pull), dtype=np.float64)
        step_to: FloatArray
        if np.all(normals @ unconstrained >= shrunk):
            step_to = unconstrained
        else:
            inner = _quadratic_in(gram, pull, theta, inside)
            if inner is None:
                return center.copy()
            step_to = inner
        moved = np.einsum("jik,jk->ji", inverse, target + step_to)
        change = max(
            float(np.max(np.abs(step_to - theta))), float(np.max(np.abs(moved - intentions)))
        )
        theta, intentions = step_to, moved
        if change < 1e-10:
            break
    if not np.all(normals @ theta - shrunk >= -1e-9):
        return center.copy()
    return np.asarray(theta, dtype=np.float64)
