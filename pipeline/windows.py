"""Cut a demonstration into fixed-length windows: net motion direction and mean force.

DESIGN step 1. Pose and wrench are put on one clock, the window edges: positions are
interpolated at the edges, forces are averaged exactly over each window (the integral of
their piecewise-linear interpolant), so every raw wrench sample counts whatever its rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pipeline.errors import NoMotionError, NoOverlapError, NoUsableWindowsError
from schemas import Demonstration, LearningParams
from schemas.arrays import FloatArray, IntArray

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
        Windows dropped because they moved less than ``min_displacement_m``.
    start_ns_total, end_ns_total
        The time span both streams cover, nanoseconds.
    travel_m
        Net displacement over the whole span, metres.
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
        start_ns = self.start_ns[keep]
        span_start, span_end = int(start_ns[0]), int(start_ns[-1]) + window_ns
        inside = (self.start_ns >= span_start) & (self.start_ns < span_end)
        slots = (span_end - span_start) // window_ns
        displacement_m = (self.direction[keep] * self.speed_m_s[keep, None]).sum(axis=0)
        return Windows(
            direction=self.direction[keep],
            force_n=self.force_n[keep],
            free_space=self.free_space[keep],
            speed_m_s=self.speed_m_s[keep],
            start_ns=start_ns,
            n_dropped=int(slots - inside.sum()),
            start_ns_total=span_start,
            end_ns_total=span_end,
            travel_m=float(np.linalg.norm(displacement_m) * window_s),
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


def make_windows(demonstration: Demonstration, params: LearningParams) -> Windows:
    """Cut ``demonstration`` into windows of ``params.window_s``.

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
    displacement_m = np.diff(position_m, axis=0)
    integral = _integral_at(wrench_t, demo.force_n, edges)
    force_n = np.diff(integral, axis=0) / window_ns
    distance_m = np.linalg.norm(displacement_m, axis=1)

    moved = distance_m >= max(params.min_displacement_m, 1e-12)
    if not moved.any():
        reach_m = float(np.max(np.linalg.norm(demo.position_m - demo.position_m[0], axis=1)))
        if reach_m < params.min_displacement_m:
            raise NoMotionError(
                f"{where}: the tool never moves: it stays within {reach_m * 1e3:.3f} mm of its "
                f"start (min_displacement_m = {params.min_displacement_m} m)"
            )
        raise NoUsableWindowsError(
            f"{where}: all {count} windows of {params.window_s} s moved less than "
            f"min_displacement_m = {params.min_displacement_m} m (largest "
            f"{distance_m.max() * 1e3:.3f} mm); lower it or lengthen window_s"
        )
    direction = displacement_m[moved] / distance_m[moved, None]
    force_kept = force_n[moved]
    force_norm = np.linalg.norm(force_kept, axis=1)
    sine = np.linalg.norm(np.cross(force_kept, direction), axis=1) / np.maximum(force_norm, 1e-300)
    return Windows(
        direction=direction,
        force_n=force_kept,
        free_space=(force_norm < params.contact_force_n)
        | (sine <= np.sin(np.radians(params.parallel_deg))),
        speed_m_s=distance_m[moved] / params.window_s,
        start_ns=edges_ns[:-1][moved],
        n_dropped=int(count - moved.sum()),
        start_ns_total=start_ns,
        end_ns_total=end_ns,
        travel_m=float(np.linalg.norm(position_m[-1] - position_m[0])),
    )
