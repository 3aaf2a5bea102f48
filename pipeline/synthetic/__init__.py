"""Synthetic kinesthetic demonstrations with known ground truth, from analytic Coulomb friction.

No physics engine: a quasi-static teacher (:class:`Teacher`) pushes a tool along simple
surfaces (:class:`FreeSpace`, :class:`Wall`, :class:`VGroove`, :class:`Cone`) and
:func:`demonstrate` records the tool's position and the contact force the environment
exerts on it, as a :class:`schemas.Demonstration`. While sliding the reading follows the
paper's eq. (1) exactly: ``F_m = F_N + |mu F_N| (-v_a)``. ``Teacher()`` is the earlier
precise teacher; ``Teacher.from_draw(HUMAN.draw(rng))`` (:mod:`pipeline.synthetic.person`)
teaches like a person (:mod:`pipeline.synthetic.hand`: varying push, pauses, tremor, an
approach and a retreat, a real sensor's offsets).

:func:`rotate_demonstration` rotates a demonstration rigidly about the base origin, for
the property "rotate every input by Q and the learned primitive rotates by Q".
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from cprim.pipeline.synthetic.scenes import ON_SURFACE_M, Cone, FreeSpace, Scene, VGroove, Wall
from cprim.pipeline.synthetic.teacher import STICK_STOP_S, Teacher, demonstrate
from cprim.schemas.demonstration import Demonstration

__all__ = [
    "ON_SURFACE_M",
    "STICK_STOP_S",
    "Cone",
    "FreeSpace",
    "Scene",
    "Teacher",
    "VGroove",
    "Wall",
    "demonstrate",
    "rotate_demonstration",
]

#: Tolerance on ``R^T R = I`` and ``det R = 1`` for a rotation matrix.
ROTATION_TOLERANCE = 1e-6


def rotate_demonstration(demo: Demonstration, rotation: npt.ArrayLike) -> Demonstration:
    """Rotate a demonstration rigidly about the origin of its frame.

    Positions, forces and torques become ``R v``; orientations ``q_R * q`` (the rotation
    applied after the tool's orientation). Timestamps, ``frame_id`` and ``source`` are kept.

    Parameters
    ----------
    demo
        The demonstration to rotate.
    rotation
        Shape (3, 3): a proper rotation matrix ``R`` (orthonormal, determinant +1).

    Returns
    -------
    Demonstration
        The rotated demonstration.

    Raises
    ------
    ValueError
        If ``rotation`` is not a 3x3 proper rotation within :data:`ROTATION_TOLERANCE`.
    """
    matrix = np.asarray(rotation, dtype=np.float64)
    if matrix.shape != (3, 3) or not np.isfinite(matrix).all():
        raise ValueError(f"rotation must be a finite 3x3 matrix, got shape {matrix.shape}")
    orthogonality = float(np.max(np.abs(matrix.T @ matrix - np.eye(3))))
    determinant = float(np.linalg.det(matrix))
    if orthogonality > ROTATION_TOLERANCE or abs(determinant - 1.0) > ROTATION_TOLERANCE:
        raise ValueError(
            f"rotation is not a proper rotation (|R^T R - I| = {orthogonality:.3g}, "
            f"det = {determinant:.6g})"
        )
    orientation = None
    if demo.orientation_xyzw is not None:
        turned = Rotation.from_matrix(matrix) * Rotation.from_quat(demo.orientation_xyzw)
        orientation = turned.as_quat()
    torque = None if demo.torque_nm is None else demo.torque_nm @ matrix.T
    return Demonstration(
        frame_id=demo.frame_id,
        source=demo.source,
        pose_t_ns=demo.pose_t_ns,
        position_m=demo.position_m @ matrix.T,
        orientation_xyzw=orientation,
        wrench_t_ns=demo.wrench_t_ns,
        force_n=demo.force_n @ matrix.T,
        torque_nm=torque,
    )
