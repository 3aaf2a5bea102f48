"""Cut a recording into demonstrations: by the teacher's events, or where the tool moves.

With teach events, each ``start`` .. ``stop`` pair is one demonstration (its label kept), a
``discard`` drops the demonstration since the last ``start``, and a ``start`` while one is
open starts it over. Without events, :func:`segment_automatic` puts speed and contact force
on one clock, runs both through hysteresis (:class:`~schemas.segmentation.SegmentationParams`
says with which thresholds and why), and cuts a segment per stretch of motion with one
contact state. Everything per sample is vectorised; only the few events are looped over.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.frames import interpolate_positions
from cprim.schemas.arrays import FloatArray, IntArray
from cprim.schemas.demonstration import Demonstration
from cprim.schemas.segmentation import (
    Segment,
    SegmentationParams,
    SegmentReason,
    TeachEvent,
    TeachEventKind,
)

BoolArray = npt.NDArray[np.bool_]


def segment_by_events(events: Sequence[TeachEvent], end_ns: int | None = None) -> list[Segment]:
    """Demonstrations marked by teach events (sorted by time here, stably).

    Parameters
    ----------
    events
        The recording's teach events.
    end_ns
        End of the recording; a ``start`` never stopped runs to it (reason
        ``unterminated``). ``None``: such a start is dropped.

    Returns
    -------
    list of Segment
        In time order; the label is the start's, else the stop's. Zero-length pairs are
        dropped.
    """
    segments: list[Segment] = []
    open_start: TeachEvent | None = None
    stopped_since_start = False
    for event in sorted(events, key=lambda e: e.t_ns):
        if event.event is TeachEventKind.START:
            open_start, stopped_since_start = event, False
        elif event.event is TeachEventKind.STOP and open_start is not None:
            if event.t_ns > open_start.t_ns:
                segments.append(
                    Segment(
                        start_ns=open_start.t_ns,
                        end_ns=event.t_ns,
                        label=open_start.label or event.label,
                        reason=SegmentReason.TEACH_EVENTS,
                    )
                )
                stopped_since_start = True
            open_start = None
        elif event.event is TeachEventKind.DISCARD:
            if open_start is not None:
                open_start = None
            elif stopped_since_start:
                segments.pop()
                stopped_since_start = False
    if open_start is not None and end_ns is not None and end_ns > open_start.t_ns:
        segments.append(
            Segment(
                start_ns=open_start.t_ns,
                end_ns=end_ns,
                label=open_start.label,
                reason=SegmentReason.UNTERMINATED,
            )
        )
    return segments


def hysteresis(values: FloatArray, on: float, off: float, initial: bool = False) -> BoolArray:
    """Two-threshold state: ``True`` from where ``values > on`` until ``values < off``.

    Parameters
    ----------
    values
        Shape (N,).
    on, off
        Thresholds, ``off <= on``.
    initial
        The state before the first sample outside ``[off, on]``.

    Returns
    -------
    numpy.ndarray
        Shape (N,), bool.
    """
    high = values > on
    decided = high | (values < off)
    last = np.maximum.accumulate(np.where(decided, np.arange(len(values)), -1))
    return np.where(last >= 0, high[np.maximum(last, 0)], initial)


def _runs(state: npt.NDArray[np.int64]) -> tuple[IntArray, IntArray]:
    """Start (inclusive) and end (exclusive) index of each run of equal values."""
    change = np.flatnonzero(np.diff(state)) + 1
    starts = np.concatenate([[0], change]).astype(np.int64)
    ends = np.concatenate([change, [len(state)]]).astype(np.int64)
    return starts, ends


def fill_short_runs(state: BoolArray, value: bool, max_samples: int) -> BoolArray:
    """Flip interior runs of ``value`` at most ``max_samples`` long (runs at the ends stay).

    Returns
    -------
    numpy.ndarray
        Shape (N,), bool: ``state`` with those runs set to ``not value``.
    """
    if len(state) == 0:
        return state.copy()
    starts, ends = _runs(state.astype(np.int64))
    short = (
        (state[starts] == value)
        & (ends - starts <= max_samples)
        & (starts > 0)
        & (ends < len(state))
    )
    flip = np.repeat(short, ends - starts)
    return np.where(flip, not value, state)


@dataclass(frozen=True)
class MotionSignals:
    """The automatic segmentation's signals on its clock.

    Attributes
    ----------
    t_ns
        Shape (K,), int64: the clock, ``step_s`` apart over the streams' overlap.
    speed_m_s
        Shape (K,): tool speed, displacement over ``smoothing_s`` (centred), m/s.
    force_n
        Shape (K,): magnitude of the mean force over ``smoothing_s`` (centred), N.
    moving, contact
        Shape (K,), bool: the states after hysteresis, pause filling and debouncing.
    """

    t_ns: IntArray
    speed_m_s: FloatArray
    force_n: FloatArray
    moving: BoolArray
    contact: BoolArray


def _mean_over(t: FloatArray, values: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    # Mean of the piecewise-linear interpolant over [lo, hi] (K,) from its running integral.
    steps = 0.5 * (values[1:] + values[:-1]) * np.diff(t)[:, None]
    integral = np.vstack([np.zeros((1, values.shape[1])), np.cumsum(steps, axis=0)])
    width = np.maximum(hi - lo, 1e-9)
    rise = np.stack([np.interp(hi, t, c) - np.interp(lo, t, c) for c in integral.T], axis=-1)
    return np.asarray(rise / width[:, None], dtype=np.float64)


def motion_signals(demonstration: Demonstration, params: SegmentationParams) -> MotionSignals:
    """Speed, force and the two states of ``demonstration`` on a ``step_s`` clock.

    Raises
    ------
    InvalidDemonstrationError
        If the pose and wrench streams do not overlap.
    """
    demo = demonstration
    start = max(int(demo.pose_t_ns[0]), int(demo.wrench_t_ns[0]))
    end = min(int(demo.pose_t_ns[-1]), int(demo.wrench_t_ns[-1]))
    if end <= start:
        raise InvalidDemonstrationError(
            f"{demo.source or 'recording'}: the pose and wrench streams do not overlap in time"
        )
    step_ns = max(round(params.step_s * 1e9), 1)
    t_ns = start + step_ns * np.arange((end - start) // step_ns + 1, dtype=np.int64)
    half_ns = round(params.smoothing_s * 1e9 / 2)
    after = np.minimum(t_ns + half_ns, end)
    before = np.maximum(t_ns - half_ns, start)
    moved = interpolate_positions(demo.pose_t_ns, demo.position_m, after)
    moved -= interpolate_positions(demo.pose_t_ns, demo.position_m, before)
    speed = np.linalg.norm(moved, axis=1) / np.maximum((after - before) * 1e-9, 1e-9)
    clock = (demo.wrench_t_ns - start).astype(np.float64) * 1e-9
    force = np.linalg.norm(
        _mean_over(clock, demo.force_n, (before - start) * 1e-9, (after - start) * 1e-9), axis=1
    )
    moving = hysteresis(speed, params.speed_on_m_s, params.speed_off_m_s)
    moving = fill_short_runs(moving, False, round(params.pause_s / params.step_s))
    contact = hysteresis(force, params.contact_on_n, params.contact_off_n)
    debounce = round(params.contact_debounce_s / params.step_s)
    contact = fill_short_runs(fill_short_runs(contact, True, debounce), False, debounce)
    return MotionSignals(t_ns=t_ns, speed_m_s=speed, force_n=force, moving=moving, contact=contact)


def segment_automatic(
    demonstration: Demonstration, params: SegmentationParams | None = None
) -> list[Segment]:
    """Cut a recording without teach events where the tool moves, and at contact changes.

    Returns
    -------
    list of Segment
        In time order, labelled ``"contact"`` or ``"free"``; the reason says what ended each
        (``pause``, ``contact_change`` or ``end_of_recording``). Segments shorter than
        ``min_duration_s`` are dropped, and free ones unless ``keep_free``.
    """
    params = params or SegmentationParams()
    signals = motion_signals(demonstration, params)
    code = signals.moving.astype(np.int64) * (1 + signals.contact.astype(np.int64))
    starts, ends = _runs(code)
    t_ns = signals.t_ns
    segments: list[Segment] = []
    min_ns = round(params.min_duration_s * 1e9)
    for start, end in zip(starts.tolist(), ends.tolist(), strict=True):
        kind = int(code[start])
        span = int(t_ns[end - 1] - t_ns[start])
        if kind == 0 or span < max(min_ns, 1) or (kind == 1 and not params.keep_free):
            continue
        if end == len(code):
            reason = SegmentReason.END_OF_RECORDING
        elif code[end] == 0:
            reason = SegmentReason.PAUSE
        else:
            reason = SegmentReason.CONTACT_CHANGE
        segments.append(
            Segment(
                start_ns=int(t_ns[start]),
                end_ns=int(t_ns[end - 1]),
                label="contact" if kind == 2 else "free",
                reason=reason,
            )
        )
    return segments


def segment(
    demonstration: Demonstration,
    events: Sequence[TeachEvent] = (),
    params: SegmentationParams | None = None,
) -> list[Segment]:
    """Cut by the teach events if there are any, else automatically.

    With events: :func:`segment_by_events`, a start never stopped running to the end of the
    recording. Without: :func:`segment_automatic` with ``params``.
    """
    if events:
        end_ns = max(int(demonstration.pose_t_ns[-1]), int(demonstration.wrench_t_ns[-1]))
        return segment_by_events(events, end_ns)
    return segment_automatic(demonstration, params)


def cut_span(demonstration: Demonstration, start_ns: int, end_ns: int) -> Demonstration:
    """The samples of ``demonstration`` with stamps in ``[start_ns, end_ns]``.

    Raises
    ------
    InvalidDemonstrationError
        If either stream keeps fewer than 2 samples; names the span and the log's stamps.
    """
    demo = demonstration
    pose = (demo.pose_t_ns >= start_ns) & (demo.pose_t_ns <= end_ns)
    wrench = (demo.wrench_t_ns >= start_ns) & (demo.wrench_t_ns <= end_ns)
    if pose.sum() < 2 or wrench.sum() < 2:
        raise InvalidDemonstrationError(
            f"{demo.source or 'recording'}: span {start_ns}-{end_ns} ns holds "
            f"{int(pose.sum())} pose and {int(wrench.sum())} wrench samples (needs 2 of each); "
            f"the log's stamps run {int(demo.pose_t_ns[0])}-{int(demo.pose_t_ns[-1])} ns"
        )
    return Demonstration(
        frame_id=demo.frame_id,
        source=demo.source,
        pose_t_ns=demo.pose_t_ns[pose],
        position_m=demo.position_m[pose],
        orientation_xyzw=None if demo.orientation_xyzw is None else demo.orientation_xyzw[pose],
        wrench_t_ns=demo.wrench_t_ns[wrench],
        force_n=demo.force_n[wrench],
        torque_nm=None if demo.torque_nm is None else demo.torque_nm[wrench],
    )


def cut_demonstration(demonstration: Demonstration, segment: Segment) -> Demonstration:
    """The samples of ``demonstration`` within ``segment`` (see :func:`cut_span`)."""
    return cut_span(demonstration, segment.start_ns, segment.end_ns)


def split_recording(
    demonstration: Demonstration,
    events: Sequence[TeachEvent] = (),
    params: SegmentationParams | None = None,
) -> list[tuple[Segment, Demonstration]]:
    """Cut a whole recording into its demonstrations, each with its segment.

    :func:`segment` (teach events if any, else automatic), then :func:`cut_demonstration`.

    Raises
    ------
    InvalidDemonstrationError
        If a segment holds fewer than 2 samples of a stream (a teach start and stop too
        close together); names the span.
    """
    return [
        (s, cut_demonstration(demonstration, s)) for s in segment(demonstration, events, params)
    ]
