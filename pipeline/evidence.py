"""What the record tells a person: warnings to act on, and learned execution parameters.

Execution parameters come from the demonstrations: travel, speed, force and time limits.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipeline.compliance import ComplianceModel
from pipeline.windows import Windows
from schemas import DemonstrationEvidence, ExecutionParams, LearningParams, LearningWarning
from schemas.arrays import FloatArray

#: Below this margin (Chebyshev radius of Phi) a small execution error leaves Phi.
NARROW_MARGIN_DEG = 2.0
#: A demonstration with fewer of its windows in the consensus disagrees with the rest.
DISAGREE_SHARE = 0.5
#: More than this share of windows dropped for not moving suggests pauses in the recording.
DROPPED_SHARE = 0.5


def _name(evidence: DemonstrationEvidence, index: int) -> str:
    return f"demonstration {index + 1}" + (f" ({evidence.source})" if evidence.source else "")


def learning_warnings(
    demonstrations: Sequence[DemonstrationEvidence],
    mean_directions: FloatArray,
    margin_rad: float,
    compliance: ComplianceModel,
    params: LearningParams,
) -> list[LearningWarning]:
    """Warnings a person can act on, in a fixed order."""
    warnings: list[LearningWarning] = []
    n = len(demonstrations)
    if n == 1:
        warnings.append(
            LearningWarning(
                code="single_demonstration",
                message="one demonstration: the number of compliant axes is poorly determined "
                f"({compliance.n_axes} chosen); give one demonstration per approach direction",
            )
        )
    in_contact = sum(d.n_windows - d.n_free_space for d in demonstrations)
    if n >= 2 and in_contact > 0.5 * sum(d.n_windows for d in demonstrations):
        cosines = np.clip(mean_directions @ mean_directions.T, -1.0, 1.0)
        spread = float(np.degrees(np.arccos(cosines.min())))
        if spread < params.alpha_deg:
            warnings.append(
                LearningWarning(
                    code="single_approach",
                    message=f"all {n} demonstrations approach from one direction (within "
                    f"{spread:.1f} deg): only that approach was learned; to use other sides of "
                    "the workpiece, demonstrate from them too",
                )
            )
    for i, demo in enumerate(demonstrations):
        if demo.n_windows and demo.n_inliers < DISAGREE_SHARE * demo.n_windows:
            warnings.append(
                LearningWarning(
                    code="demonstration_disagrees",
                    message=f"{_name(demo, i)} disagrees with the rest: only {demo.n_inliers} of "
                    f"its {demo.n_windows} windows admit the learned direction, and it was left "
                    "out of the choice of axes; check it or remove it",
                )
            )
        total = demo.n_windows + demo.n_dropped
        if demo.n_dropped > DROPPED_SHARE * total:
            warnings.append(
                LearningWarning(
                    code="windows_dropped",
                    message=f"{_name(demo, i)}: {demo.n_dropped} of {total} windows moved less "
                    f"than {params.min_displacement_m * 1e3:g} mm and were dropped; cut pauses "
                    "out of the demonstration",
                )
            )
    margin_deg = float(np.degrees(margin_rad))
    if margin_deg < NARROW_MARGIN_DEG:
        warnings.append(
            LearningWarning(
                code="narrow_margin",
                message=f"the feasible region is narrow (margin {margin_deg:.2f} deg): the "
                "demonstrations barely agree, and a small error in execution leaves it",
            )
        )
    return warnings


def execution_params(windows: Sequence[Windows]) -> ExecutionParams:
    """Execution parameters learned from the demonstrations.

    Speed: the median window speed. Travel: the longest net displacement of a demonstration.
    Force limit: twice the 95th percentile of the demonstrated force, at least 20 N. Time
    limit: three times the travel (with its margin) at that speed, at least 5 s.
    """
    speed = float(np.median(np.concatenate([w.speed_m_s for w in windows])))
    travel = max(w.travel_m for w in windows)
    force = np.concatenate([np.linalg.norm(w.force_n, axis=1) for w in windows])
    defaults = ExecutionParams()
    speed = float(np.clip(speed, 1e-3, 2.0))
    travel = float(np.clip(travel, 1e-3, 10.0))
    return ExecutionParams(
        speed_m_s=speed,
        travel_m=travel,
        stall_speed_m_s=0.1 * speed,
        force_limit_n=max(20.0, 2.0 * float(np.percentile(force, 95))),
        time_limit_s=max(5.0, 3.0 * travel * (1.0 + defaults.travel_margin) / speed),
    )
