"""The rotational part: a desired angular direction (or none) and 0-3 compliant axes.

docs/algorithm.md#the-rotation. The rotation windows (:mod:`pipeline.rotation_windows`) of
every demonstration, referred to the reference point, go through the translational chain
with the turn's axis for the motion and the torque for the force: constraint polygons,
voting, the consensus, Phi, its Chebyshev centre, the chosen direction and the axis
decision, all the translational functions, which see only unit vectors and their forces.

Before that, one decision the translational method never needs: whether the teacher meant
to turn at all. The paper's assumption, motion not along the desired direction is caused by
contact, gives the test: a contact can turn the tool only along the torque it exerts. If
most of the turning (by angle) is in windows whose torque is along the turn, the contact
did it, and there is no desired angular direction: the orientation is held and the turns
are compliance (:mod:`pipeline.rotation_axes`). The same when no demonstration turns more
than ``min_total_rotation_deg``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cprim.pipeline.agreement import agreed_direction
from cprim.pipeline.compliance import BIC_PARAMETERS, contact_deflections, fit_compliance
from cprim.pipeline.constraints import project_regions
from cprim.pipeline.direction import chebyshev_center, consensus_point, intersection, vote
from cprim.pipeline.errors import EmptyIntersectionError
from cprim.pipeline.geometry import angles_to_vectors, normalize, rotation_to_z
from cprim.pipeline.rotation_axes import contact_turns, hold_compliance
from cprim.pipeline.rotation_windows import RotationWindows
from cprim.schemas import LearningParams, LearningWarning
from cprim.schemas.arrays import FloatArray
from cprim.schemas.rotation import (
    RotationalDemonstrationEvidence,
    RotationalEvidence,
    RotationalExecution,
    RotationalPart,
    RotationParams,
)

#: A demonstration with fewer of its windows admitting the direction disagrees.
DISAGREE_SHARE = 0.5
#: The slowest torque limit, N m.
TORQUE_LIMIT_FLOOR_NM = 1.0


def _mean_axis(w: RotationWindows) -> FloatArray | None:
    total = w.axis.sum(axis=0)
    return normalize(total) if len(w) and np.linalg.norm(total) > 1e-9 else None


def _execution(
    windows: Sequence[RotationWindows], direction: FloatArray | None
) -> RotationalExecution:
    torques = [np.linalg.norm(w.torque_nm, axis=1) for w in windows if len(w)]
    peak = float(np.percentile(np.concatenate(torques), 95)) if torques else 0.0
    limit = max(TORQUE_LIMIT_FLOOR_NM, 2.0 * peak)
    if direction is None:
        return RotationalExecution(speed_rad_s=0.0, travel_rad=0.0, torque_limit_nm=limit)
    speeds = np.concatenate([w.speed_rad_s for w in windows if len(w)])
    travel = max(float(np.sum(w.rotation_vector_rad @ direction)) for w in windows)
    return RotationalExecution(
        speed_rad_s=float(np.clip(np.median(speeds), 0.0, 20.0)),
        travel_rad=float(np.clip(travel, 0.0, 6.3)),
        torque_limit_nm=limit,
    )


def _evidence_per_demo(
    windows: Sequence[RotationWindows],
    names: Sequence[str],
    inliers: Sequence[int],
    psi: FloatArray,
    used: Sequence[bool],
) -> list[RotationalDemonstrationEvidence]:
    rows = []
    for w, name, n_in, point, use in zip(windows, names, inliers, psi, used, strict=True):
        axis = _mean_axis(w)
        rows.append(
            RotationalDemonstrationEvidence(
                source=name,
                n_windows=len(w),
                n_free_space=int(w.free_space.sum()),
                n_contact_driven=int(w.contact_driven.sum()),
                n_inliers=n_in,
                rotation_deg=w.rotation_deg,
                mean_axis=None if axis is None else (axis[0], axis[1], axis[2]),
                contact_rotation_rad=(float(point[0]), float(point[1]), float(point[2])),
                used_for_axes=bool(use),
            )
        )
    return rows


def learn_rotation(
    windows: Sequence[RotationWindows],
    names: Sequence[str],
    reference_point_m: FloatArray,
    params: LearningParams,
    rotation: RotationParams,
) -> RotationalPart:
    """Learn the rotational part from each demonstration's rotation windows.

    Parameters
    ----------
    windows, names
        One per demonstration, in order.
    reference_point_m
        Shape (3,): the point the torques are about, tool frame, metres (recorded).
    params
        The shared parameters: ``alpha_deg``, ``grid_deg``, ``polygon``, ...,
        ``min_inlier_fraction``.
    rotation
        The rotational thresholds and variances.

    Raises
    ------
    EmptyIntersectionError
        The turns contradict each other (their mean axes cancel, or no consensus).
    """
    point = (float(reference_point_m[0]), float(reference_point_m[1]), float(reference_point_m[2]))
    turning = [w.rotation_deg >= rotation.min_total_rotation_deg and len(w) > 0 for w in windows]
    angle = np.concatenate([w.angle_rad for w in windows])
    driven = np.concatenate([~w.contact_driven for w in windows])
    share = float(angle[driven].sum() / angle.sum()) if angle.sum() > 0.0 else 0.0
    warnings: list[LearningWarning] = []
    if not any(turning) or share <= rotation.driven_share:
        psi, spread = contact_turns(windows, rotation.torque_residual_nm)
        axes, bic, log_likelihood = hold_compliance(psi, spread, rotation.hold_sigma_rad2)
        if not any(turning):
            largest = max(w.rotation_deg for w in windows)
            warnings.append(
                LearningWarning(
                    code="rotation_held",
                    message=f"no demonstration turns more than min_total_rotation_deg = "
                    f"{rotation.min_total_rotation_deg:g} deg (largest {largest:.1f} deg): "
                    "no angular direction, the orientation is held",
                )
            )
        else:
            warnings.append(
                LearningWarning(
                    code="rotation_by_contact",
                    message=f"the contact explains the turning ({1.0 - share:.0%} of it is "
                    "along the contact torque): no angular direction, the orientation is "
                    f"held with {len(axes)} compliant axes",
                )
            )
        evidence = RotationalEvidence(
            n_windows=len(angle),
            n_inliers=0,
            driven_share=share,
            bic=list(bic),
            bic_parameters=[0, 1, 2, 3],
            log_likelihood=list(log_likelihood),
            demonstrations=_evidence_per_demo(
                windows, names, [0] * len(windows), psi, [True] * len(windows)
            ),
            warnings=warnings,
            params=rotation,
        )
        return RotationalPart(
            reference_point_m=point,
            direction=None,
            compliant_axes=[tuple(a) for a in axes],
            execution=_execution(windows, None),
            evidence=evidence,
        )
    used_windows = [w for w, t in zip(windows, turning, strict=True) if t]
    used_index = [i for i, t in enumerate(turning) if t]
    axis = np.concatenate([w.axis for w in used_windows])
    torque = np.concatenate([w.torque_nm for w in used_windows])
    free = np.concatenate([w.free_space for w in used_windows])
    owner = np.repeat(np.arange(len(used_windows)), [len(w) for w in used_windows])
    means = np.stack([normalize(w.axis.sum(axis=0)) for w in used_windows])
    center = means.sum(axis=0)
    if np.linalg.norm(center) < 0.05 * len(used_windows):
        raise EmptyIntersectionError(
            "rotation: the demonstrations turn in opposite directions (their mean axes "
            "cancel): they cannot share a desired angular direction"
        )
    projection = rotation_to_z(center)
    polygons = project_regions(axis, torque, free, projection, params)
    grid = vote(polygons, np.radians(params.grid_deg))
    inliers = polygons.contains(consensus_point(grid))
    if inliers.mean() <= params.min_inlier_fraction:
        raise EmptyIntersectionError(
            f"rotation: the constraints do not intersect: {int(inliers.sum())} of "
            f"{len(polygons)} turning windows agree on an angular direction, not above "
            f"min_inlier_fraction = {params.min_inlier_fraction}"
        )
    phi = intersection(polygons, inliers)
    center_rad, margin_rad = chebyshev_center(phi, np.radians(params.grid_deg))
    chosen = agreed_direction(
        axis[inliers],
        torque[inliers],
        free[inliers],
        owner[inliers],
        projection_from_base=projection,
        phi_rad=phi,
        center_rad=center_rad,
        margin_rad=margin_rad,
    )
    direction = projection.T @ angles_to_vectors(chosen)
    n_in = np.bincount(owner, weights=inliers, minlength=len(used_windows))
    used = n_in / np.maximum(np.bincount(owner, minlength=len(used_windows)), 1) >= DISAGREE_SHARE
    psi, spread = contact_deflections(
        direction,
        axis[inliers],
        torque[inliers],
        contact=~free[inliers],
        owner=owner[inliers],
        count=len(used_windows),
        residual_n=rotation.torque_residual_nm,
    )
    model = fit_compliance(
        means, direction, rotation.sigma_rad2, psi_rad=psi, spread_rad=spread, used=used
    )
    warnings.extend(
        LearningWarning(
            code="rotation_demonstration_disagrees",
            message=f"{names[used_index[j]]}: only {int(n_in[j])} of its "
            f"{len(used_windows[j])} turning windows admit the angular direction; left "
            "out of the choice of rotational axes",
        )
        for j in np.flatnonzero(~used).tolist()
    )
    to_z = rotation_to_z(direction)
    all_in = [0] * len(windows)
    all_psi = np.zeros((len(windows), 3))
    all_used = [False] * len(windows)
    for j, i in enumerate(used_index):
        all_in[i] = int(n_in[j])
        all_psi[i] = to_z.T @ np.array([psi[j, 0], psi[j, 1], 0.0])
        all_used[i] = bool(used[j])
    evidence = RotationalEvidence(
        n_windows=len(polygons),
        n_inliers=int(inliers.sum()),
        driven_share=share,
        projection_from_base=tuple(tuple(row) for row in projection),
        feasible_region_rad=[(float(p[0]), float(p[1])) for p in phi],
        chebyshev_center_rad=(float(center_rad[0]), float(center_rad[1])),
        direction_rad=(float(chosen[0]), float(chosen[1])),
        margin_rad=margin_rad,
        bic=list(model.bic),
        bic_parameters=list(BIC_PARAMETERS),
        log_likelihood=list(model.log_likelihood),
        demonstrations=_evidence_per_demo(windows, names, all_in, all_psi, all_used),
        warnings=warnings,
        params=rotation,
    )
    return RotationalPart(
        reference_point_m=point,
        direction=tuple(direction),
        compliant_axes=[tuple(a) for a in model.axes],
        execution=_execution(used_windows, direction),
        evidence=evidence,
    )
