"""Segmentation: teach events, hysteresis, and automatic cuts of signals with known boundaries."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.segmentation import (
    cut_demonstration,
    fill_short_runs,
    hysteresis,
    motion_signals,
    segment,
    segment_automatic,
    segment_by_events,
    split_recording,
)
from cprim.schemas import Demonstration
from cprim.schemas.segmentation import (
    Segment,
    SegmentationParams,
    SegmentReason,
    TeachEvent,
    TeachEventKind,
)

S = 1_000_000_000


def ev(t_s: float, kind: str, label: str = "") -> TeachEvent:
    return TeachEvent(t_ns=round(t_s * S), event=TeachEventKind(kind), label=label)


def spans(segments: list[Segment]) -> list[tuple[float, float, str, str]]:
    return [(s.start_ns / S, s.end_ns / S, s.label, s.reason.value) for s in segments]


def test_start_stop_pairs_keep_labels_and_discard_drops_since_the_last_start() -> None:
    events = [
        ev(1, "start", "insert"),
        ev(3, "stop"),
        ev(4, "start", "slide"),
        ev(5, "discard"),  # drops the open one
        ev(6, "start", "slide"),
        ev(8, "stop", "slide (stop label)"),
        ev(9, "start"),
        ev(10, "stop", "named at stop"),
        ev(10.5, "discard"),  # drops the one just stopped
        ev(10.7, "discard"),  # nothing left since the last start: no effect
        ev(11, "stop"),  # a stop without a start: ignored
    ]
    assert spans(segment_by_events(events)) == [
        (1.0, 3.0, "insert", "teach_events"),
        (6.0, 8.0, "slide", "teach_events"),
    ]


def test_events_are_sorted_restarts_replace_and_an_open_start_runs_to_the_end() -> None:
    events = [ev(7, "start", "last"), ev(2, "stop"), ev(1, "start", "a"), ev(1.5, "start", "b")]
    assert spans(segment_by_events(events, end_ns=9 * S)) == [
        (1.5, 2.0, "b", "teach_events"),
        (7.0, 9.0, "last", "unterminated"),
    ]
    assert spans(segment_by_events(events)) == [(1.5, 2.0, "b", "teach_events")]
    assert segment_by_events([ev(1, "start"), ev(1, "stop")]) == []  # zero length


def test_hysteresis_needs_both_thresholds_to_switch() -> None:
    values = np.array([0, 3, 6, 4, 2, 4, 0.5, 4, 11.0])
    np.testing.assert_array_equal(hysteresis(values, on=5.0, off=1.0), [0, 0, 1, 1, 1, 1, 0, 0, 1])
    np.testing.assert_array_equal(hysteresis(np.array([3.0, 3.0]), 5, 1, initial=True), [1, 1])


def test_fill_short_runs_only_inside() -> None:
    state = np.array([0, 0, 1, 1, 0, 1, 1, 0, 0, 0, 1, 0], dtype=bool)
    np.testing.assert_array_equal(
        fill_short_runs(state, False, 2), [0, 0, 1, 1, 1, 1, 1, 0, 0, 0, 1, 0]
    )
    np.testing.assert_array_equal(
        fill_short_runs(state, True, 1), [0, 0, 1, 1, 0, 1, 1, 0, 0, 0, 0, 0]
    )


def make_recording(
    pieces: list[tuple[float, float, float]], *, flicker_s: float | None = None
) -> Demonstration:
    """Pieces of (duration s, speed m/s, force N); pose at 100 Hz, wrench at 200 Hz."""
    edges = np.concatenate([[0.0], np.cumsum([p[0] for p in pieces])])
    pose_t = np.arange(0.0, edges[-1] + 1e-9, 0.01)
    wrench_t = np.arange(0.0, edges[-1] + 1e-9, 0.005)
    piece_of = lambda t: np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(pieces) - 1)  # noqa: E731
    speed = np.array([p[1] for p in pieces])[piece_of(pose_t)]
    distance = np.concatenate([[0.0], np.cumsum(speed[:-1] * np.diff(pose_t))])
    direction = np.array([0.6, 0.0, -0.8])
    force = np.array([p[2] for p in pieces])[piece_of(wrench_t)]
    if flicker_s is not None:
        force = np.where(np.abs(wrench_t - flicker_s) < 0.02, 0.0, force)
    return Demonstration(
        source="synthetic",
        pose_t_ns=np.round(pose_t * S).astype(np.int64),
        position_m=distance[:, None] * direction,
        wrench_t_ns=np.round(wrench_t * S).astype(np.int64) + 1_000_000,
        force_n=force[:, None] * np.array([0.0, 0.0, 1.0]),
    )


STILL, SLIDE = 0.0, 0.03  # m/s


def test_automatic_cuts_at_motion_contact_changes_and_long_pauses() -> None:
    demo = make_recording(
        [
            (1.0, STILL, 0.0),
            (2.0, SLIDE, 0.3),  # free motion
            (1.0, SLIDE, 10.0),  # touches: contact motion...
            (0.2, STILL, 10.0),  # ...a short hesitation does not end it
            (0.8, SLIDE, 10.0),
            (1.0, STILL, 10.0),  # a long pause ends it
            (1.0, SLIDE, 0.0),  # free again until the recording ends
        ]
    )
    found = spans(segment_automatic(demo))
    expected = [
        (1.0, 3.0, "free", "contact_change"),
        (3.0, 5.0, "contact", "pause"),
        (6.0, 7.0, "free", "end_of_recording"),
    ]
    assert [f[2:] for f in found] == [e[2:] for e in expected]
    # Boundaries within half the smoothing span plus one step.
    np.testing.assert_allclose(
        [f[:2] for f in found], [e[:2] for e in expected], atol=0.05 + 0.01 + 1e-9
    )


def test_short_motions_are_dropped_free_ones_on_request_and_contact_flicker_is_ignored() -> None:
    demo = make_recording(
        [(1.0, STILL, 0.0), (0.3, SLIDE, 0.0), (1.0, STILL, 0.0), (2.0, SLIDE, 8.0)],
        flicker_s=3.5,
    )
    found = spans(segment_automatic(demo))
    assert [f[2:] for f in found] == [("contact", "end_of_recording")]
    assert found[0][0] == pytest.approx(2.3, abs=0.061)
    free_only = make_recording([(1.0, STILL, 0.0), (2.0, SLIDE, 0.0)])
    assert segment_automatic(free_only, SegmentationParams(keep_free=False)) == []
    assert len(segment_automatic(free_only)) == 1


def test_signals_are_on_the_requested_clock() -> None:
    demo = make_recording([(1.0, STILL, 0.0), (1.0, SLIDE, 5.0)])
    signals = motion_signals(demo, SegmentationParams(step_s=0.02))
    assert np.all(np.diff(signals.t_ns) == 20_000_000)
    assert signals.speed_m_s[-20:] == pytest.approx(SLIDE, rel=1e-6)
    assert signals.force_n[-20:] == pytest.approx(5.0, rel=1e-6)
    assert signals.moving[-1]
    assert signals.contact[-1]
    assert not signals.moving[0]


def test_segment_prefers_teach_events() -> None:
    demo = make_recording([(1.0, STILL, 0.0), (2.0, SLIDE, 5.0)])
    by_events = segment(demo, [ev(0.5, "start", "x")])
    assert spans(by_events) == [(0.5, 3.001, "x", "unterminated")]  # the wrench ends last
    assert spans(segment(demo))[0][2:] == ("contact", "end_of_recording")


def test_split_recording_pairs_each_segment_with_its_demonstration() -> None:
    demo = make_recording([(1.0, STILL, 0.0), (2.0, SLIDE, 5.0), (1.0, STILL, 5.0)])
    ((only, cut),) = split_recording(demo)
    assert only.label == "contact"
    assert cut.pose_t_ns[0] >= only.start_ns
    assert cut.pose_t_ns[-1] <= only.end_ns
    labelled = split_recording(demo, [ev(1.2, "start", "a"), ev(2.5, "stop")])
    assert [(s.label, len(d.pose_t_ns)) for s, d in labelled] == [("a", 131)]


def test_cut_demonstration_keeps_the_samples_in_the_span() -> None:
    demo = make_recording([(1.0, STILL, 0.0), (2.0, SLIDE, 5.0)])
    cut = cut_demonstration(
        demo, Segment(start_ns=S, end_ns=2 * S, label="x", reason=SegmentReason.TEACH_EVENTS)
    )
    assert cut.pose_t_ns[0] == S
    assert cut.pose_t_ns[-1] == 2 * S
    assert (cut.wrench_t_ns >= S).all()
    assert (cut.wrench_t_ns <= 2 * S).all()
    assert cut.source == "synthetic"
    assert len(cut.force_n) == len(cut.wrench_t_ns)
    tiny = Segment(start_ns=S, end_ns=S + 1000, reason=SegmentReason.PAUSE)
    with pytest.raises(InvalidDemonstrationError, match="holds 1 pose and 0 wrench samples"):
        cut_demonstration(demo, tiny)


def test_parameters_and_segments_are_validated() -> None:
    with pytest.raises(ValidationError, match="speed_off_m_s"):
        SegmentationParams(speed_on_m_s=0.01, speed_off_m_s=0.02)
    with pytest.raises(ValidationError, match="contact_off_n"):
        SegmentationParams(contact_on_n=1.0, contact_off_n=2.0)
    with pytest.raises(ValidationError, match="ends"):
        Segment(start_ns=5, end_ns=5, reason=SegmentReason.PAUSE)
    with pytest.raises(ValidationError):
        TeachEvent(t_ns=0, event="restart")
