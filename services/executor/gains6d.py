"""The 6x6 stiffness and damping of a version-2 primitive (translation and rotation).

docs/algorithm.md#reproduction for the translational law; the rotational block here.
``K = blockdiag(K_t, K_r)``, ``D = blockdiag(D_t, D_r)``, base frame, about the record's
reference point:

- ``K_t``, ``D_t``: the version-1 law of the translational part
  (:func:`services.executor.control.impedance_gains`): stiff along the direction and the
  remaining axes, ``compliant_stiffness_n_m`` along the compliant axes, damping
  ``2 zeta sqrt(k m)``.
- ``K_r = R_r V_r R_r^T``: ``R_r``'s columns are the rotational compliant axes, then the
  rest (:func:`rotation_basis`); ``V_r`` holds ``compliant_stiffness_nm_rad`` on the
  compliant axes and ``stiffness_nm_rad`` on the others (the angular direction among them:
  the stiff law turns the tool about it).
- ``D_r = damping_nms_rad`` on every rotational axis (a compliant one too: a limp axis with
  none would carry the tool's spin on after the contact let go, as a translational one).

No off-diagonal blocks: the reference point is the centre of compliance, where a force
makes no torque.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationalPart
from cprim.services.executor.control import Gains, frame_basis, impedance_gains
from cprim.services.executor.options import ControllerOptions


def rotation_basis(direction: npt.ArrayLike | None, compliant_axes: npt.ArrayLike) -> FloatArray:
    """The rotation ``R_r`` whose first columns are the rotational compliant axes.

    Parameters
    ----------
    direction
        Shape (3,): the unit angular direction, or ``None`` (a held orientation).
    compliant_axes
        Shape (n, 3): orthonormal axes; n <= 2 beside a direction, n <= 3 without one.

    Returns
    -------
    numpy.ndarray
        Shape (3, 3), orthonormal and right-handed. With a direction it is
        :func:`~services.executor.control.frame_basis` (column 2 the direction); without
        one the axes in order, completed by the base axes furthest from them.
    """
    axes = np.asarray(compliant_axes, dtype=np.float64).reshape(-1, 3)
    if direction is not None:
        return frame_basis(direction, axes)
    columns: list[FloatArray] = []
    for axis in axes:
        residual = axis - sum(((axis @ c) * c for c in columns), np.zeros(3))
        columns.append(residual / np.linalg.norm(residual))
    while len(columns) < 3:
        candidates = [e - sum(((e @ c) * c for c in columns), np.zeros(3)) for e in np.eye(3)]
        best = max(candidates, key=lambda r: float(np.linalg.norm(r)))
        columns.append(best / np.linalg.norm(best))
    basis: FloatArray = np.column_stack(columns)
    if np.linalg.det(basis) < 0.0:
        basis[:, 2] = -basis[:, 2]  # the same line: K_r and the compliance are unchanged
    return basis


@dataclass(frozen=True)
class Gains6:
    """The 6-D impedance gains of a version-2 record, base frame, about the reference point.

    Attributes
    ----------
    translational
        The version-1 gains of the translational part.
    rotation_basis
        Shape (3, 3): ``R_r`` (:func:`rotation_basis`).
    rotational_stiffness_diag_nm_rad, rotational_damping_diag_nms_rad
        Shape (3,): ``V_r`` and the per-axis damping, along ``R_r``'s columns.
    """

    translational: Gains
    rotation_basis: FloatArray
    rotational_stiffness_diag_nm_rad: FloatArray
    rotational_damping_diag_nms_rad: FloatArray

    @property
    def rotational_stiffness_nm_rad(self) -> FloatArray:
        """``K_r = R_r V_r R_r^T``, shape (3, 3), N m/rad."""
        r = self.rotation_basis
        k: FloatArray = r @ np.diag(self.rotational_stiffness_diag_nm_rad) @ r.T
        return k

    @property
    def rotational_damping_nms_rad(self) -> FloatArray:
        """``D_r``, shape (3, 3), N m s/rad."""
        r = self.rotation_basis
        d: FloatArray = r @ np.diag(self.rotational_damping_diag_nms_rad) @ r.T
        return d

    @property
    def stiffness(self) -> FloatArray:
        """``K = blockdiag(K_t, K_r)``, shape (6, 6): N/m and N m/rad."""
        k = np.zeros((6, 6))
        k[:3, :3] = self.translational.stiffness_n_m
        k[3:, 3:] = self.rotational_stiffness_nm_rad
        return k

    @property
    def damping(self) -> FloatArray:
        """``D = blockdiag(D_t, D_r)``, shape (6, 6): N s/m and N m s/rad."""
        d = np.zeros((6, 6))
        d[:3, :3] = self.translational.damping_n_s_m
        d[3:, 3:] = self.rotational_damping_nms_rad
        return d


def rotational_gains(rotation: RotationalPart) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(R_r, V_r, d_r)`` of a rotational part (module docstring)."""
    execution = rotation.execution
    n_axes = rotation.n_compliant_axes
    stiffness = np.array(
        [
            execution.compliant_stiffness_nm_rad if i < n_axes else execution.stiffness_nm_rad
            for i in (0, 1, 2)
        ]
    )
    damping = np.full(3, execution.damping_nms_rad)
    return rotation_basis(rotation.direction, rotation.compliant_axes), stiffness, damping


def impedance_gains_6d(
    record: PrimitiveRecordV2, mass_kg: float, options: ControllerOptions | None = None
) -> Gains6:
    """The 6x6 gains of ``record`` for a tool of ``mass_kg`` (module docstring).

    Raises
    ------
    ValueError
        If the record has no rotational part (run its translational record instead).
    """
    if record.rotation is None:
        raise ValueError(
            "the record has no rotational part: run record.translational_record() with the 3-D law"
        )
    basis, stiffness, damping = rotational_gains(record.rotation)
    translational = impedance_gains(record.translational_record(), mass_kg, options)
    return Gains6(translational, basis, stiffness, damping)


__all__ = ["Gains6", "impedance_gains_6d", "rotation_basis", "rotational_gains"]
