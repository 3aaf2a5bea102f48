"""The whole learning chain: demonstrations -> primitive record (docs/algorithm.md)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version

import numpy as np
import numpy.typing as npt

from cprim.pipeline.agreement import agreed_direction
from cprim.pipeline.compliance import (
    BIC_PARAMETERS,
    ComplianceModel,
    contact_deflections,
    fit_compliance,
)
from cprim.pipeline.constraints import Polygons, project_regions
from cprim.pipeline.direction import VoteGrid, chebyshev_center, consensus_point, intersection, vote
from cprim.pipeline.errors import EmptyIntersectionError, InvalidDemonstrationError
from cprim.pipeline.evidence import DISAGREE_SHARE, execution_params, learning_warnings
from cprim.pipeline.geometry import angles_to_vectors, normalize, rotation_to_z
from cprim.pipeline.phases import (
    choose_primitive,
    cut_warning,
    outlier_spans,
    released,
    split_phases,
)
from cprim.pipeline.sanity import check_direction, check_passivity, passivity_warning
from cprim.pipeline.stability import window_stability
from cprim.pipeline.windows import Windows, make_windows
from cprim.schemas import (
    CutSpan,
    Demonstration,
    DemonstrationEvidence,
    Evidence,
    LearningParams,
    LearningWarning,
    PrimitiveRecord,
    Provenance,
    SourceRange,
)
from cprim.schemas.arrays import FloatArray, IntArray

#: Mean of the demonstrations' unit directions shorter than this: they cancel (two
#: demonstrations more than 174 degrees apart), and no projection centre exists.
_CANCEL = 0.05


@dataclass(frozen=True)
class LearningResult:
    """A primitive record and the intermediate results behind it (for figures and tests).

    Attributes
    ----------
    record
        The primitive record.
    windows
        One per demonstration: the windows of the span learned from (``pipeline.phases``
        cuts lead-ins, lead-outs, releases and strokes back).
    projection_from_base
        Shape (3, 3): rotation into the projection frame (mean motion direction -> +z).
    polygons
        Theta of every window, all demonstrations concatenated.
    polygon_owner
        Shape (P,), int: the demonstration each polygon came from.
    grid
        The vote grid.
    consensus_rad
        Shape (2,): vector median of the maximal cells.
    inliers
        Shape (P,), bool: polygons containing the consensus point.
    phi_rad
        Shape (V, 2): the feasible region Phi (counter-clockwise vertices).
    center_rad, margin_rad
        The Chebyshev centre (2,) and radius of Phi.
    chosen_rad
        Shape (2,): the chosen direction in Phi (:func:`pipeline.agreement.agreed_direction`).
    compliance
        The compliance model.
    """

    record: PrimitiveRecord
    windows: tuple[Windows, ...]
    projection_from_base: FloatArray
    polygons: Polygons
    polygon_owner: IntArray
    grid: VoteGrid
    consensus_rad: FloatArray
    inliers: npt.NDArray[np.bool_]
    phi_rad: FloatArray
    center_rad: FloatArray
    margin_rad: float
    chosen_rad: FloatArray
    compliance: ComplianceModel


def _package_version() -> str:
    try:
        return version("compliant-primitives")
    except PackageNotFoundError:
        return "unknown"


def _mean_direction(windows: Windows) -> FloatArray:
    return normalize(windows.direction.sum(axis=0))


def _frame_id(demonstrations: Sequence[Demonstration]) -> str:
    frames = sorted({demo.frame_id for demo in demonstrations})
    if len(frames) > 1:
        raise InvalidDemonstrationError(
            f"demonstrations are in different frames {frames}: transform them to one base frame"
        )
    return frames[0]


def analyse(
    demonstrations: Sequence[Demonstration], params: LearningParams | None = None
) -> LearningResult:
    """Learn a primitive and keep every intermediate result.

    Parameters
    ----------
    demonstrations
        One or more demonstrations of the same motion, in one base frame.
    params
        Learning parameters; the paper's values by default.

    Raises
    ------
    pipeline.errors.PipelineError
        A subclass naming what is wrong and in which demonstration.
    """
    params = params or LearningParams()
    if not demonstrations:
        raise InvalidDemonstrationError("no demonstrations given")
    frame_id = _frame_id(demonstrations)
    windows = tuple(make_windows(demo, params) for demo in demonstrations)
    names = [demo.source or f"demonstration {i + 1}" for i, demo in enumerate(demonstrations)]
    t0_ns = [min(int(d.pose_t_ns[0]), int(d.wrench_t_ns[0])) for d in demonstrations]
    phases = [split_phases(w, params.window_s, params.force_residual_n) for w in windows]
    passivity = [  # physical sanity before any answer (pipeline.sanity)
        check_passivity(w, released(p, len(w)), name, params.force_residual_n)
        for w, p, name in zip(windows, phases, names, strict=True)
    ]
    choices = [
        choose_primitive(w, p, name, t0, params.window_s, max_retrace_deg=2.0 * params.alpha_deg)
        for w, p, name, t0 in zip(windows, phases, names, t0_ns, strict=True)
    ]
    windows = tuple(
        w.subset(c.keep, params.window_s) if c.cut else w
        for w, c in zip(windows, choices, strict=True)
    )
    mean_directions = np.stack([_mean_direction(w) for w in windows])
    center = mean_directions.sum(axis=0)
    if np.linalg.norm(center) < _CANCEL * len(windows):
        raise EmptyIntersectionError(
            "the demonstrations move in opposite directions (their mean directions cancel): "
            "they cannot share a desired direction"
        )
    projection_from_base = rotation_to_z(center)
    polygons = project_regions(
        np.concatenate([w.direction for w in windows]),
        np.concatenate([w.force_n for w in windows]),
        np.concatenate([w.free_space for w in windows]),
        projection_from_base,
        params,
    )
    owner = np.repeat(np.arange(len(windows)), [len(w) for w in windows])
    grid = vote(polygons, np.radians(params.grid_deg))
    consensus = consensus_point(grid)
    inliers = polygons.contains(consensus)
    share = float(inliers.mean())
    if share <= params.min_inlier_fraction:
        disagree = "; ".join(
            outlier_spans(w, ~inliers[owner == i], names[i], t0_ns[i], params.window_s)
            for i, w in enumerate(windows)
            if not inliers[owner == i].all()
        )
        raise EmptyIntersectionError(
            f"the constraints do not intersect: at most {int(inliers.sum())} of {len(polygons)} "
            f"windows ({share:.0%}) agree on a direction, not above min_inlier_fraction = "
            f"{params.min_inlier_fraction}; the demonstrations contradict each other; "
            f"windows outside the consensus: {disagree}"
        )
    phi = intersection(polygons, inliers)
    center_rad, margin_rad = chebyshev_center(phi, np.radians(params.grid_deg))
    chosen_rad = agreed_direction(
        np.concatenate([w.direction for w in windows])[inliers],
        np.concatenate([w.force_n for w in windows])[inliers],
        np.concatenate([w.free_space for w in windows])[inliers],
        owner[inliers],
        projection_from_base=projection_from_base,
        phi_rad=phi,
        center_rad=center_rad,
        margin_rad=margin_rad,
    )
    direction = projection_from_base.T @ angles_to_vectors(chosen_rad)
    against_motion = check_direction(direction, mean_directions, names)
    # Alg. 4 uses the demonstrations the direction was learned from: not those that disagree.
    inlier_share = np.bincount(owner, weights=inliers) / np.bincount(owner)
    psi_rad, spread_rad = contact_deflections(
        direction,
        np.concatenate([w.direction for w in windows])[inliers],
        np.concatenate([w.force_n for w in windows])[inliers],
        contact=~np.concatenate([w.free_space for w in windows])[inliers],
        owner=owner[inliers],
        count=len(windows),
        residual_n=2.0 * params.force_residual_n,
    )
    compliance = fit_compliance(
        mean_directions,
        direction,
        params.sigma_rad2,
        psi_rad=psi_rad,
        spread_rad=spread_rad,
        used=inlier_share >= DISAGREE_SHARE,
    )

    per_demo = [
        DemonstrationEvidence(
            source=demo.source,
            n_windows=len(w),
            n_dropped=w.n_dropped,
            n_free_space=int(w.free_space.sum()),
            n_inliers=int(inliers[owner == i].sum()),
            mean_direction=tuple(mean_directions[i]),
            phi_rad=tuple(compliance.phi_rad[i]),
            contact_deflection_rad=tuple(compliance.psi_rad[i]),
            used_for_axes=bool(compliance.used[i]),
            travel_m=w.travel_m,
            used_start_ns=w.start_ns_total,
            used_end_ns=w.end_ns_total,
            cut=[CutSpan(start_ns=a, end_ns=b, reason=r) for a, b, r in choices[i].cut],
            n_positive_work=passivity[i].n_positive,
        )
        for i, (demo, w) in enumerate(zip(demonstrations, windows, strict=True))
    ]
    sanity_warnings = [
        *(
            LearningWarning(code="force_doubtful", message=m)
            for m in map(passivity_warning, passivity, names)
            if m
        ),
        *(
            LearningWarning(code="phases_cut", message=cut_warning(c, w, name, t0))
            for c, w, name, t0 in zip(choices, windows, names, t0_ns, strict=True)
            if c.cut
        ),
        *(LearningWarning(code="direction_against_motion", message=m) for m in against_motion),
    ]
    stability = window_stability(
        lambda other: analyse(demonstrations, other).record,
        params,
        tuple(direction),
        compliance.n_axes,
        len(polygons),
    )
    evidence = Evidence(
        n_demonstrations=len(demonstrations),
        n_windows=len(polygons),
        n_inliers=int(inliers.sum()),
        projection_center=tuple(normalize(center)),
        projection_from_base=tuple(tuple(row) for row in projection_from_base),
        feasible_region_rad=[tuple(p) for p in phi],
        chebyshev_center_rad=tuple(center_rad),
        direction_rad=tuple(chosen_rad),
        margin_rad=margin_rad,
        bic=tuple(compliance.bic),
        bic_parameters=BIC_PARAMETERS,
        log_likelihood=tuple(compliance.log_likelihood),
        demonstrations=per_demo,
        warnings=[
            *learning_warnings(
                per_demo,
                mean_directions,
                margin_rad,
                compliance,
                params,
                windows=windows,
                inliers=inliers,
                stability=stability,
            ),
            *sanity_warnings,
        ],
        window_stability=stability,
    )
    record = PrimitiveRecord(
        frame_id=frame_id,
        direction=tuple(direction),
        compliant_axes=[tuple(axis) for axis in compliance.axes],
        execution=execution_params(windows),
        evidence=evidence,
        provenance=Provenance(
            sources=[
                SourceRange(source=demo.source, start_ns=w.start_ns_total, end_ns=w.end_ns_total)
                for demo, w in zip(demonstrations, windows, strict=True)
            ],
            params=params,
            package_version=_package_version(),
        ),
    )
    return LearningResult(
        record=record,
        windows=windows,
        projection_from_base=projection_from_base,
        polygons=polygons,
        polygon_owner=owner,
        grid=grid,
        consensus_rad=consensus,
        inliers=inliers,
        phi_rad=phi,
        center_rad=center_rad,
        margin_rad=margin_rad,
        chosen_rad=chosen_rad,
        compliance=compliance,
    )


def learn(
    demonstrations: Sequence[Demonstration], params: LearningParams | None = None
) -> PrimitiveRecord:
    """Learn a compliant motion primitive from demonstrations (the public entry).

    Parameters
    ----------
    demonstrations
        One or more demonstrations of the same motion, in one base frame.
    params
        Learning parameters; the paper's values by default.

    Returns
    -------
    PrimitiveRecord
        Direction, compliant axes, execution parameters, evidence and provenance.
    """
    return analyse(demonstrations, params).record
