"""What the record tells a person: warnings to act on, and learned execution parameters.

Execution parameters come from the demonstrations: travel, speed, force and time limits.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from cprim.pipeline.compliance import ComplianceModel
from cprim.pipeline.stability import stability_warning
from cprim.pipeline.windows import Windows
from cprim.schemas import DemonstrationEvidence, ExecutionParams, LearningParams, LearningWarning
from cprim.schemas.arrays import FloatArray
from cprim.schemas.primitive import WindowStability

#: Below this margin (Chebyshev radius of Phi) a small execution error leaves Phi.
NARROW_MARGIN_DEG = 2.0
#: Slowest stall speed, m/s. A robot's velocity is estimated from its poses (the executor
#: fits 80 ms of them): pose noise of 0.05 mm per sample at 100 Hz gives about 0.8 mm/s per
#: axis, 1.3 mm/s in 3-D. A tool at rest must read as stalled: below 0.1 of a person's
#: slow 7 mm/s (0.7 mm/s) it never would. 3 mm/s, the record's default, is 2.3x the noise.
STALL_FLOOR_M_S = 0.003
#: A demonstration with fewer of its windows in the consensus disagrees with the rest.
DISAGREE_SHARE = 0.5
#: More than this share of a demonstration's time at rest (dropped) is worth a warning.
DROPPED_SHARE = 0.5
#: At least this share of a demonstration's windows below ``contact_force_n``: no contact.
NO_CONTACT_SHARE = 0.9
#: Rest shorter than this (seconds) is not enough to judge the force at rest: a teacher
#: stops for about half a second at the end of a stroke, pressing.
MIN_REST_S = 1.0
#: More than this share of the windows at rest reading contact suggests a bias.
REST_CONTACT_SHARE = 0.5
#: Spans listed in one warning; the rest are counted.
MAX_SPANS = 6


def _name(evidence: DemonstrationEvidence, index: int) -> str:
    return f"demonstration {index + 1}" + (f" ({evidence.source})" if evidence.source else "")


def _runs_s(
    windows: Windows, selected: npt.NDArray[np.bool_], max_gap_ns: int
) -> list[tuple[float, float]]:
    """Spans of the ``selected`` windows, seconds from the start.

    Selected windows next to each other are merged into one run, also across a gap of
    dropped base windows up to ``max_gap_ns`` (no other window lies between them).
    """
    runs: list[tuple[int, int]] = []
    previous = -2
    for index in np.flatnonzero(selected).tolist():
        start, end = int(windows.start_ns[index]), int(windows.end_ns[index])
        if index == previous + 1 and start - runs[-1][1] <= max_gap_ns:
            runs[-1] = (runs[-1][0], end)
        else:
            runs.append((start, end))
        previous = index
    origin = windows.start_ns_total
    return [((a - origin) * 1e-9, (b - origin) * 1e-9) for a, b in runs]


def _spans_text(spans: list[tuple[float, float]]) -> str:
    text = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b in spans[:MAX_SPANS])
    more = len(spans) - MAX_SPANS
    return text + (f" and {more} more" if more > 0 else "")


def _per_demonstration(
    evidence: DemonstrationEvidence,
    index: int,
    windows: Windows,
    inliers: npt.NDArray[np.bool_],
    params: LearningParams,
) -> list[LearningWarning]:
    """The warnings about one demonstration: its outliers, its pauses, its contact force."""
    warnings: list[LearningWarning] = []
    name = _name(evidence, index)
    if evidence.n_windows and evidence.n_inliers < DISAGREE_SHARE * evidence.n_windows:
        warnings.append(
            LearningWarning(
                code="demonstration_disagrees",
                message=f"{name} disagrees with the rest: only {evidence.n_inliers} of "
                f"its {evidence.n_windows} windows admit the learned direction, and it was left "
                "out of the choice of axes; check it or remove it",
            )
        )
    if not inliers.all():
        spans = _runs_s(windows, ~inliers, round(params.max_window_s * 1e9))
        n_out = int((~inliers).sum())
        warnings.append(
            LearningWarning(
                code="outlier_windows",
                message=f"{name}: {n_out} of its {len(inliers)} windows "
                f"{'does' if n_out == 1 else 'do'} not admit the learned direction, at "
                f"{_spans_text(spans)} from its start: a push "
                "against the motion there (a return stroke, the hand pulling back)? Check "
                "them, or learn from a span without them (cprim learn FILE@START:END)",
            )
        )
    window_ns = round(params.window_s * 1e9)
    total = evidence.n_dropped + int(np.sum((windows.end_ns - windows.start_ns) // window_ns))
    if evidence.n_dropped > DROPPED_SHARE * total:
        warnings.append(
            LearningWarning(
                code="windows_dropped",
                message=f"{name}: {evidence.n_dropped} of its {total} windows of window_s = "
                f"{params.window_s:g} s did not move min_displacement_m = "
                f"{params.min_displacement_m * 1e3:g} mm even merged up to max_window_s = "
                f"{params.max_window_s:g} s, and were dropped; if it moves slower than "
                f"{params.min_displacement_m / params.max_window_s * 1e3:.2g} mm/s, lower "
                "min_displacement_m or raise max_window_s",
            )
        )
    force_norm = np.linalg.norm(windows.force_n, axis=1)
    light = int(np.sum(force_norm < params.contact_force_n))
    if len(windows) and light >= NO_CONTACT_SHARE * len(windows):
        warnings.append(
            LearningWarning(
                code="no_contact",
                message=f"{name}: {light} of its {len(windows)} windows have a mean force below "
                f"contact_force_n = {params.contact_force_n:g} N (median "
                f"{float(np.median(force_norm)):.2f} N), so they count as free space: if the "
                "tool was meant to touch the workpiece, either the pushes were too light (push "
                "harder, or lower contact_force_n) or the gravity compensation removed too "
                "much (check the tool's mass and centre of gravity)",
            )
        )
    rest_norm = np.linalg.norm(windows.rest_force_n, axis=1)
    rest_contact = int(np.sum(rest_norm >= params.contact_force_n))
    # Over the whole recording: a lead-in cut off (pipeline.phases) still shows the bias.
    n_rest = len(windows.rest_force_n)
    if n_rest * params.window_s >= MIN_REST_S and rest_contact > REST_CONTACT_SHARE * n_rest:
        mean = windows.rest_force_n.mean(axis=0)
        vector = ", ".join(f"{v:+.2f}" for v in mean)
        warnings.append(
            LearningWarning(
                code="force_at_rest",
                message=f"{name}: {rest_contact} of its {n_rest} windows at rest "
                f"(no motion) read contact, mean force at rest [{vector}] N "
                f"(|F| {float(np.linalg.norm(mean)):.2f} N): unless the tool was held pressed "
                "against the workpiece then, the wrench has an uncompensated bias; compensate "
                "it (the tool model's force_bias_n) or raise contact_force_n above it",
            )
        )
    return warnings


def learning_warnings(
    demonstrations: Sequence[DemonstrationEvidence],
    mean_directions: FloatArray,
    margin_rad: float,
    compliance: ComplianceModel,
    params: LearningParams,
    *,
    windows: Sequence[Windows],
    inliers: npt.NDArray[np.bool_],
    stability: WindowStability | None = None,
) -> list[LearningWarning]:
    """Warnings a person can act on, in a fixed order.

    Parameters
    ----------
    demonstrations, windows
        The evidence and the windows of each demonstration, in the same order.
    mean_directions
        Shape (D, 3): unit mean motion direction of each demonstration, base frame.
    margin_rad
        Chebyshev radius of Phi, radians.
    compliance
        The compliance model.
    params
        The learning parameters.
    inliers
        Shape (W,), bool: the windows of all demonstrations, concatenated in order, that
        contain the consensus point.
    stability
        The learning at other window lengths, if it was checked.
    """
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
    if n >= 2:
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
    bounds = np.cumsum([0, *(len(w) for w in windows)])
    for i, (demo, demo_windows) in enumerate(zip(demonstrations, windows, strict=True)):
        own = inliers[bounds[i] : bounds[i + 1]]
        warnings.extend(_per_demonstration(demo, i, demo_windows, own, params))
    margin_deg = float(np.degrees(margin_rad))
    if margin_deg < NARROW_MARGIN_DEG:
        warnings.append(
            LearningWarning(
                code="narrow_margin",
                message=f"the feasible region is narrow (margin {margin_deg:.2f} deg): the "
                "demonstrations barely agree, and a small error in execution leaves it",
            )
        )
    unstable = stability_warning(stability, params)
    if unstable is not None:
        warnings.append(unstable)
    return warnings


def execution_params(windows: Sequence[Windows]) -> ExecutionParams:
    """Execution parameters learned from the demonstrations.

    Speed: the median window speed. Travel: the longest net displacement of a demonstration.
    Stall speed: a tenth of the speed, at least :data:`STALL_FLOOR_M_S`. Force limit: twice
    the 95th percentile of the demonstrated force, at least 20 N. Time limit: three times
    the travel (with its margin) at that speed, at least 5 s.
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
        stall_speed_m_s=max(0.1 * speed, STALL_FLOOR_M_S),
        force_limit_n=max(20.0, 2.0 * float(np.percentile(force, 95))),
        time_limit_s=max(5.0, 3.0 * travel * (1.0 + defaults.travel_margin) / speed),
    )
