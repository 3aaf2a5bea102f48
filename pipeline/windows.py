"""Cut a demonstration into windows: net motion direction and mean force.

docs/algorithm.md#windows. Pose and wrench are put on one clock, the edges of base windows of
``window_s``: positions are interpolated at the edges, forces are averaged exactly over each
window (the integral of their piecewise-linear interpolant), so every raw wrench sample
counts whatever its rate.

A window must move ``min_displacement_m`` to give a direction. A base window that moves less
grows: consecutive base windows are merged until the net displacement reaches it, up to
``max_window_s`` (see ``schemas/params.py``). A slow but steady demonstration thus gives
fewer, longer windows, while a pause (the tool held still much longer than ``max_window_s``)
gives none. A merged window starts at the latest base edge from which it still moves
``min_displacement_m``, so a window leaving a pause does not carry the pause's force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.pipeline.errors import NoMotionError, NoOverlapError, NoUsableWindowsError
from cprim.schemas import Demonstration, LearningParams
from cprim.schemas.arrays import FloatArray, IntArray

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Windows:
    """The windows of one demonstration that moved enough to give a constraint.

    Attributes
    ----------
    direction
        Shape (W, 3): unit net displacement ``v_a`` of each window, base frame.
    force_n
        Shape (W, 3): mean force ``F_m`` of each window, newtons, base frame.
    free_space
        Shape (W,), bool: no contact: the mean force is below ``contact_force_n``, or it is
        within ``parallel_deg`` of the motion (the error plane of eq. 2 is then undefined).
    speed_m_s
        Shape (W,): net displacement over window length, m/s.
    start_ns
        Shape (W,), int64: start time of each window.
    n_dropped
        Base windows (of ``window_s``) in no window: they did not move
        ``min_displacement_m`` within ``max_window_s``.
    start_ns_total, end_ns_total
        The time span both streams cover, nanoseconds.
    travel_m
        Net displacement over the whole span, metres.
    end_ns
        Shape (W,), int64: end time of each window (``start_ns`` plus a whole number of
        base windows).
    rest_force_n
        Shape (n_dropped, 3): mean force of each dropped base window (the tool at rest or
        nearly), newtons, base frame.
    """

    direction: FloatArray
    force_n: FloatArray
    free_space: BoolArray
    speed_m_s: FloatArray
    start_ns: IntArray
    n_dropped: int
    start_ns_total: int
    end_ns_total: int
    travel_m: float
    end_ns: IntArray
    rest_force_n: FloatArray

    def __len__(self) -> int:
        return int(self.direction.shape[0])

    def subset(self, keep: BoolArray, window_s: float) -> Windows:
        """The windows where ``keep`` is true, as the windows of a shorter demonstration.

        Parameters
        ----------
        keep
            Shape (W,), bool: the windows to keep; at least one.
        window_s
            The window length the windows were cut with, seconds.

        Returns
        -------
        Windows
            ``start_ns_total``/``end_ns_total`` span the kept windows; ``travel_m`` is their
            net displacement; ``n_dropped`` counts the windows dropped for not moving within
            that span.
        """
        window_ns = round(window_s * 1e9)
        start_ns, end_ns = self.start_ns[keep], self.end_ns[keep]
        span_start, span_end = int(start_ns[0]), int(end_ns[-1])
        duration_s = (end_ns - start_ns) * 1e-9
        covered_ns = int((end_ns - start_ns).sum())
        displacement_m = (self.direction[keep] * (self.speed_m_s[keep] * duration_s)[:, None]).sum(
            axis=0
        )
        return Windows(
            direction=self.direction[keep],
            force_n=self.force_n[keep],
            free_space=self.free_space[keep],
            speed_m_s=self.speed_m_s[keep],
            start_ns=start_ns,
            n_dropped=max(0, (span_end - span_start - covered_ns) // window_ns),
            start_ns_total=span_start,
            end_ns_total=span_end,
            travel_m=float(np.linalg.norm(displacement_m)),
            end_ns=end_ns,
            rest_force_n=self.rest_force_n,
        )


def _integral_at(t: FloatArray, values: FloatArray, at: FloatArray) -> FloatArray:
    """Integral from ``t[0]`` to ``at`` of the piecewise-linear interpolant of ``values``.

    ``t`` (M,), ``values`` (M, 3), ``at`` (K,) within ``[t[0], t[-1]]`` -> (K, 3).
    """
    dt = np.diff(t)
    segments = 0.5 * (values[1:] + values[:-1]) * dt[:, None]
    cumulative = np.vstack([np.zeros((1, values.shape[1])), np.cumsum(segments, axis=0)])
    index = np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 2)
    tau = (at - t[index])[:, None]
    slope = (values[index + 1] - values[index]) / dt[index][:, None]
    return np.asarray(cumulative[index] + values[index] * tau + 0.5 * slope * tau**2)


def _interpolate(t: FloatArray, values: FloatArray, at: FloatArray) -> FloatArray:
    return np.stack([np.interp(at, t, values[:, axis]) for axis in range(3)], axis=-1)


def _reach(position_m: FloatArray, min_m: float, longest: int) -> IntArray:
    """Base windows each start needs to move ``min_m``.

    ``position_m`` (B + 1, 3) at the base edges -> (B,): the smallest ``k <= longest`` with
    ``|p[i + k] - p[i]| >= min_m``, or 0 where there is none.
    """
    count = position_m.shape[0] - 1
    reach = np.zeros(count, dtype=np.int64)
    pending = np.arange(count)
    for k in range(1, longest + 1):
        pending = pending[pending + k <= count]
        if not pending.size:
            break
        moved = np.linalg.norm(position_m[pending + k] - position_m[pending], axis=1) >= min_m
        reach[pending[moved]] = k
        pending = pending[~moved]
    return reach


def _spans(position_m: FloatArray, reach: IntArray, min_m: float) -> tuple[IntArray, IntArray]:
    """Merge base windows, left to right, into windows that move ``min_m``.

    Returns the first and one-past-last base window of each, shape (W,) each. A start that
    cannot reach ``min_m`` is skipped (its base window dropped); a merged window is then
    trimmed to its latest start that still moves ``min_m`` to its end.
    """
    first: list[int] = []
    last: list[int] = []
    steps = reach.tolist()
    i = 0
    while i < len(steps):
        k = steps[i]
        if k == 0:
            i += 1
            continue
        j = i + k
        if k > 1:
            later = np.linalg.norm(position_m[i + 1 : j] - position_m[j], axis=1) >= min_m
            if later.any():
                i += 1 + int(np.flatnonzero(later)[-1])
        first.append(i)
        last.append(j)
        i = j
    return np.asarray(first, dtype=np.int64), np.asarray(last, dtype=np.int64)


def make_windows(demonstration: Demonstration, params: LearningParams) -> Windows:
    """Cut ``demonstration`` into windows of ``params.window_s``, merged where needed.

    A window moving less than ``params.min_displacement_m`` is merged with the next ones up
    to ``params.max_window_s``; base windows that never get there are dropped.

    Raises
    ------
    NoOverlapError
        The pose and wrench streams do not overlap in time.
    NoUsableWindowsError
        The overlap is shorter than one window, or every window moved too little.
    NoMotionError
        The tool never gets ``min_displacement_m`` away from where it started.
    """
    demo = demonstration
    where = demo.source or "demonstration"
    start_ns = max(int(demo.pose_t_ns[0]), int(demo.wrench_t_ns[0]))
    end_ns = min(int(demo.pose_t_ns[-1]), int(demo.wrench_t_ns[-1]))
    if end_ns <= start_ns:
        pose_s = demo.pose_t_ns[[0, -1]] * 1e-9
        wrench_s = demo.wrench_t_ns[[0, -1]] * 1e-9
        raise NoOverlapError(
            f"{where}: pose covers {pose_s[0]:.3f}-{pose_s[1]:.3f} s and wrench "
            f"{wrench_s[0]:.3f}-{wrench_s[1]:.3f} s: the streams do not overlap in time"
        )
    window_ns = round(params.window_s * 1e9)
    count = (end_ns - start_ns) // window_ns
    if count < 1:
        raise NoUsableWindowsError(
            f"{where}: pose and wrench overlap for {(end_ns - start_ns) * 1e-9:.3f} s, "
            f"shorter than one window ({params.window_s} s)"
        )
    edges_ns = start_ns + window_ns * np.arange(count + 1, dtype=np.int64)
    # Times relative to the start keep float64 exact to the nanosecond for hours.
    pose_t = (demo.pose_t_ns - start_ns).astype(np.float64)
    wrench_t = (demo.wrench_t_ns - start_ns).astype(np.float64)
    edges = (edges_ns - start_ns).astype(np.float64)

    position_m = _interpolate(pose_t, demo.position_m, edges)
    integral = _integral_at(wrench_t, demo.force_n, edges)
    min_m = max(params.min_displacement_m, 1e-12)
    longest = max(1, round(params.max_window_s * 1e9) // window_ns)
    first, last = _spans(position_m, _reach(position_m, min_m, longest), min_m)
    if not first.size:
        reach_m = float(np.max(np.linalg.norm(demo.position_m - demo.position_m[0], axis=1)))
        if reach_m < params.min_displacement_m:
            raise NoMotionError(
                f"{where}: the tool never moves: it stays within {reach_m * 1e3:.3f} mm of its "
                f"start (min_displacement_m = {params.min_displacement_m} m)"
            )
        largest_m = float(np.linalg.norm(np.diff(position_m, axis=0), axis=1).max())
        raise NoUsableWindowsError(
            f"{where}: none of the {count} windows of {params.window_s} s moved "
            f"min_displacement_m = {params.min_displacement_m} m, even merged up to "
            f"max_window_s = {params.max_window_s} s (largest base window "
            f"{largest_m * 1e3:.3f} mm); lower min_displacement_m or raise max_window_s"
        )
    displacement_m = position_m[last] - position_m[first]
    distance_m = np.linalg.norm(displacement_m, axis=1)
    duration_ns = (last - first) * window_ns
    direction = displacement_m / distance_m[:, None]
    force_n = (integral[last] - integral[first]) / duration_ns[:, None]
    force_norm = np.linalg.norm(force_n, axis=1)
    sine = np.linalg.norm(np.cross(force_n, direction), axis=1) / np.maximum(force_norm, 1e-300)
    marks = np.zeros(count + 1, dtype=np.int64)
    np.add.at(marks, first, 1)
    np.add.at(marks, last, -1)
    rest = np.flatnonzero(np.cumsum(marks[:-1]) == 0)
    return Windows(
        direction=direction,
        force_n=force_n,
        free_space=(force_norm < params.contact_force_n)
        | (sine <= np.sin(np.radians(params.parallel_deg))),
        speed_m_s=distance_m / (duration_ns * 1e-9),
        start_ns=edges_ns[first],
        n_dropped=int(rest.size),
        start_ns_total=start_ns,
        end_ns_total=end_ns,
        travel_m=float(np.linalg.norm(position_m[-1] - position_m[0])),
        end_ns=edges_ns[last],
        rest_force_n=(integral[rest + 1] - integral[rest]) / window_ns,
    )
