"""Does the learning depend on the window length? Repeat it at other ``window_s``.

The paper fixes the window at 20 samples (0.2 s at 100 Hz); nothing in the method says the
primitive should change when the window does. This repeats the whole chain on the same
demonstrations at each of ``params.stability_windows_s`` (and the record's own
``window_s``, which is not re-run) and reports the direction and axis count of each, the
largest angle between the directions, and whether they hold: counts equal and directions
within ``alpha_deg / 2`` of each other.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cprim.pipeline.errors import PipelineError
from cprim.pipeline.geometry import angle_between_deg
from cprim.schemas import LearningParams, LearningWarning, PrimitiveRecord
from cprim.schemas.primitive import StabilityRun, WindowStability


def _ns(window_s: float) -> int:
    return round(window_s * 1e9)


def window_stability(
    learn_at: Callable[[LearningParams], PrimitiveRecord],
    params: LearningParams,
    direction: tuple[float, float, float],
    n_compliant_axes: int,
    n_windows: int,
) -> WindowStability | None:
    """The learning repeated at ``params.stability_windows_s``.

    Parameters
    ----------
    learn_at
        The chain on the same demonstrations with other parameters.
    params
        The parameters of the record; ``window_s`` is replaced per run, and the runs do not
        check their own stability.
    direction, n_compliant_axes, n_windows
        What the record learned at ``params.window_s``: unit 3-vector (base frame), axis
        count, number of windows.

    Returns
    -------
    WindowStability or None
        None when ``stability_windows_s`` is empty.
    """
    if not params.stability_windows_s:
        return None
    own = StabilityRun(
        window_s=params.window_s,
        direction=direction,
        n_compliant_axes=n_compliant_axes,
        n_windows=n_windows,
    )
    runs = {_ns(params.window_s): own}
    for window_s in params.stability_windows_s:
        if _ns(window_s) in runs:
            continue
        try:
            record = learn_at(
                params.model_copy(update={"window_s": window_s, "stability_windows_s": ()})
            )
        except PipelineError as exc:
            runs[_ns(window_s)] = StabilityRun(window_s=window_s, error=" ".join(str(exc).split()))
            continue
        runs[_ns(window_s)] = StabilityRun(
            window_s=window_s,
            direction=record.direction,
            n_compliant_axes=record.n_compliant_axes,
            n_windows=record.evidence.n_windows if record.evidence else None,
        )
    ordered = [runs[key] for key in sorted(runs)]
    learned = [run for run in ordered if run.direction is not None]
    directions = np.array([run.direction for run in learned])
    angles = angle_between_deg(directions[:, None, :], directions[None, :, :])
    max_angle_deg = float(np.max(angles))
    agree = len({run.n_compliant_axes for run in learned}) == 1
    return WindowStability(
        runs=ordered,
        max_angle_deg=max_angle_deg,
        axis_counts_agree=agree,
        stable=agree and max_angle_deg <= params.alpha_deg / 2.0,
    )


def stability_warning(
    stability: WindowStability | None, params: LearningParams
) -> LearningWarning | None:
    """A warning when the record's axis count or direction depends on ``window_s``."""
    if stability is None or stability.stable:
        return None
    learned = [run for run in stability.runs if run.direction is not None]
    counts = ", ".join(f"{run.n_compliant_axes} at {run.window_s:g} s" for run in learned)
    parts = []
    if not stability.axis_counts_agree:
        parts.append(f"the number of compliant axes changes with window_s ({counts})")
    if stability.max_angle_deg > params.alpha_deg / 2.0:
        parts.append(
            f"the directions learned at window_s {', '.join(f'{r.window_s:g}' for r in learned)} s "
            f"are up to {stability.max_angle_deg:.1f} deg apart (more than alpha/2 = "
            f"{params.alpha_deg / 2.0:g} deg)"
        )
    return LearningWarning(
        code="window_unstable",
        message="; ".join(parts) + ": the result rests on the window length, not only on the "
        "demonstrations; check them for pauses and pushes against the motion, or add "
        "demonstrations",
    )
