"""Cut a demonstration into rotation windows: the turn and the mean torque of each.

docs/algorithm.md#rotation-windows. The translational windows' rules, for orientations:
base windows of ``window_s`` from the start of the span; orientations interpolated at the
edges (slerp), torques averaged over each window (the cumulative trapezoid of the samples,
interpolated at the edges). A window must turn ``min_rotation_deg``; one that turns less
grows up to ``max_window_s``, starting at the latest base edge from which it still turns
that much; base windows that never do are dropped.

A window's turn is the rotation ``R_b R_a^T`` between its edge orientations, written in the
base frame as a rotation vector ``angle * axis``; its axis is the angular analogue of the
translational ``v_a``, its mean torque (about the reference point) that of ``F_m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.pipeline.frames import interpolate_rotations, rotations
from cprim.schemas import Demonstration, LearningParams
from cprim.schemas.arrays import FloatArray, IntArray
from cprim.schemas.rotation import RotationParams

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class RotationWindows:
    """The windows of one demonstration that turned enough to give an axis.

    Attributes
    ----------
    axis
        Shape (W, 3): unit rotation axis of each window's turn, base frame.
    angle_rad
        Shape (W,): the turn's angle, radians (> 0).
    torque_nm
        Shape (W, 3): mean torque about the reference point, N m, base frame.
    free_space
        Shape (W,), bool: the torque is below ``contact_torque_nm``, or within
        ``parallel_deg`` of the axis (the error plane of eq. 2 is then undefined).
    contact_driven
        Shape (W,), bool: a torque of at least ``contact_torque_nm`` within
        ``90 - alpha`` degrees of the turn: the contact could have turned the tool.
    start_ns, end_ns
        Shape (W,), int64: the window's edges.
    rotation_deg
        Angle between the span's first and last orientation, degrees.
    n_dropped
        Base windows in no window.
    """

    axis: FloatArray
    angle_rad: FloatArray
    torque_nm: FloatArray
    free_space: BoolArray
    contact_driven: BoolArray
    start_ns: IntArray
    end_ns: IntArray
    rotation_deg: float
    n_dropped: int

    def __len__(self) -> int:
        return int(self.axis.shape[0])

    @property
    def rotation_vector_rad(self) -> FloatArray:
        """Shape (W, 3): ``angle * axis`` of each window, radians, base frame."""
        return np.asarray(self.axis * self.angle_rad[:, None], dtype=np.float64)

    @property
    def speed_rad_s(self) -> FloatArray:
        """Shape (W,): the turn's angle over the window's length, rad/s."""
        return np.asarray(self.angle_rad / ((self.end_ns - self.start_ns) * 1e-9))


def _angle(a_xyzw: FloatArray, b_xyzw: FloatArray) -> FloatArray:
    # Angle of R_b R_a^T for pairs of quaternions (K, 4): 2 atan2(|v|, |w|) of q_b q_a^-1.
    dot = np.abs(np.einsum("ij,ij->i", a_xyzw, b_xyzw))
    return np.asarray(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


def _spans(edges_xyzw: FloatArray, min_rad: float, longest: int) -> tuple[list[int], list[int]]:
    """Greedy left to right: the first and one-past-last base window of each window."""
    first: list[int] = []
    last: list[int] = []
    count = len(edges_xyzw) - 1
    i = 0
    while i < count:
        ends = np.arange(i + 1, min(i + longest, count) + 1)
        turned = _angle(np.repeat(edges_xyzw[i : i + 1], len(ends), axis=0), edges_xyzw[ends])
        reached = np.flatnonzero(turned >= min_rad)
        if not reached.size:
            i += 1
            continue
        j = int(ends[reached[0]])
        starts = np.arange(i + 1, j)
        if starts.size:
            later = _angle(
                edges_xyzw[starts], np.repeat(edges_xyzw[j : j + 1], starts.size, axis=0)
            )
            still = np.flatnonzero(later >= min_rad)
            if still.size:
                i = int(starts[still[-1]])
        first.append(i)
        last.append(j)
        i = j
    return first, last


def make_rotation_windows(
    demonstration: Demonstration,
    params: LearningParams,
    rotation: RotationParams,
    span_ns: tuple[int, int] | None = None,
) -> RotationWindows:
    """Cut ``demonstration`` (referred to the reference point) into rotation windows.

    Parameters
    ----------
    demonstration
        With ``orientation_xyzw`` and ``torque_nm`` (``pipeline.wrench_point``).
    params
        ``window_s``, ``max_window_s``, ``alpha_deg``, ``parallel_deg``.
    rotation
        ``min_rotation_deg``, ``contact_torque_nm``.
    span_ns
        The span to cut (the translational chain's primitive span); the streams' overlap
        by default.

    Returns
    -------
    RotationWindows
        Possibly empty: a demonstration that does not turn gives no window.
    """
    demo = demonstration
    if demo.orientation_xyzw is None or demo.torque_nm is None:
        raise ValueError("make_rotation_windows needs orientations and torques")
    start_ns = max(int(demo.pose_t_ns[0]), int(demo.wrench_t_ns[0]))
    end_ns = min(int(demo.pose_t_ns[-1]), int(demo.wrench_t_ns[-1]))
    if span_ns is not None:
        start_ns, end_ns = max(start_ns, span_ns[0]), min(end_ns, span_ns[1])
    window_ns = round(params.window_s * 1e9)
    count = max((end_ns - start_ns) // window_ns, 0)
    edges_ns = start_ns + window_ns * np.arange(count + 1, dtype=np.int64)
    edges_xyzw = interpolate_rotations(demo.pose_t_ns, demo.orientation_xyzw, edges_ns)
    ends_xyzw = interpolate_rotations(
        demo.pose_t_ns, demo.orientation_xyzw, np.array([start_ns, end_ns], dtype=np.int64)
    )
    rotation_deg = float(np.degrees(_angle(ends_xyzw[:1], ends_xyzw[1:])[0]))
    longest = max(1, round(params.max_window_s * 1e9) // window_ns)
    first, last = _spans(edges_xyzw, np.radians(rotation.min_rotation_deg), longest)
    a, b = np.asarray(first, dtype=np.int64), np.asarray(last, dtype=np.int64)
    turn = (
        (rotations(edges_xyzw[b]) * rotations(edges_xyzw[a]).inv()).as_rotvec()
        if a.size
        else np.zeros((0, 3))
    )
    turn = np.asarray(turn, dtype=np.float64).reshape(-1, 3)
    angle = np.linalg.norm(turn, axis=1)
    axis = turn / np.maximum(angle, 1e-300)[:, None]
    # Mean torque: the cumulative trapezoid of the samples, interpolated at the edges.
    t = (demo.wrench_t_ns - start_ns).astype(np.float64)
    steps = 0.5 * (demo.torque_nm[1:] + demo.torque_nm[:-1]) * np.diff(t)[:, None]
    cumulative = np.vstack([np.zeros((1, 3)), np.cumsum(steps, axis=0)])
    at = (edges_ns - start_ns).astype(np.float64)
    integral = np.stack([np.interp(at, t, cumulative[:, k]) for k in range(3)], axis=-1)
    torque = (integral[b] - integral[a]) / (((b - a) * window_ns)[:, None]) if a.size else turn
    norm = np.linalg.norm(torque, axis=1)
    cosine = np.einsum("ij,ij->i", torque, axis) / np.maximum(norm, 1e-300)
    strong = norm >= rotation.contact_torque_nm
    parallel = np.sqrt(np.clip(1.0 - cosine**2, 0.0, 1.0)) <= np.sin(
        np.radians(params.parallel_deg)
    )
    covered = np.zeros(count, dtype=bool)
    for i, j in zip(first, last, strict=True):
        covered[i:j] = True
    return RotationWindows(
        axis=axis,
        angle_rad=angle,
        torque_nm=np.asarray(torque, dtype=np.float64).reshape(-1, 3),
        free_space=~strong | parallel,
        contact_driven=strong & (cosine > np.sin(np.radians(params.alpha_deg))),
        start_ns=edges_ns[a],
        end_ns=edges_ns[b],
        rotation_deg=rotation_deg,
        n_dropped=int((~covered).sum()),
    )
