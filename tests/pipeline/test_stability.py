"""The learning repeated at other window lengths: evidence, and a warning when it moves."""

from __future__ import annotations

import numpy as np
import pytest

from cprim.pipeline import learn
from cprim.pipeline.errors import NoUsableWindowsError
from cprim.pipeline.stability import stability_warning, window_stability
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas import LearningParams, PrimitiveRecord
from cprim.schemas.params import STABILITY_WINDOWS_S

DOWN = (0.0, 0.0, -1.0)
FREE = (0.0, 0.0, 0.0)


def test_funnel_is_stable_over_window_lengths() -> None:
    record = learn(funnel_set([0, 90]), LearningParams(stability_windows_s=STABILITY_WINDOWS_S))
    stability = record.evidence.window_stability
    assert [run.window_s for run in stability.runs] == [0.1, 0.2, 0.5, 1.0]
    assert [run.n_compliant_axes for run in stability.runs] == [2, 2, 2, 2]
    assert stability.stable
    assert stability.axis_counts_agree
    assert stability.max_angle_deg < 5.0
    own = next(run for run in stability.runs if run.window_s == 0.2)
    assert own.direction == record.direction
    assert own.n_windows == record.evidence.n_windows
    assert "window_unstable" not in [w.code for w in record.evidence.warnings]


def test_not_checked_by_default() -> None:
    assert learn(funnel_set([0, 90])).evidence.window_stability is None


def test_a_case_built_to_disagree_is_warned_about(path_demo) -> None:
    # A quick approach straight down (1.5 s at 3 cm/s), then a slow slide 50 degrees off
    # (6 s at 1.5 mm/s). Their free-space cones (alpha = 20 degrees) do not meet. At 0.1 s
    # the approach has most windows (15 against about 8) and wins; at 1 s the slide does
    # (6 against 2): the learned direction turns by about 50 degrees.
    tilt = np.radians(50.0)
    slide = (0.0015 * np.sin(tilt), 0.0, -0.0015 * np.cos(tilt))
    demos = [
        path_demo([(1.5, (0.0, 0.0, -0.03), FREE), (6.0, slide, FREE)], seed=s) for s in (1, 2)
    ]
    record = learn(demos, LearningParams(window_s=0.1, stability_windows_s=(0.1, 1.0)))
    stability = record.evidence.window_stability
    assert not stability.stable
    assert stability.max_angle_deg > 40.0
    short, long = stability.runs
    assert np.degrees(np.arccos(-short.direction[2])) < 5.0
    assert np.degrees(np.arccos(-long.direction[2])) > 40.0
    messages = [w.message for w in record.evidence.warnings if w.code == "window_unstable"]
    assert len(messages) == 1
    assert "more than alpha/2 = 10 deg" in messages[0]


def fake_record(direction, n_axes: int) -> PrimitiveRecord:
    axes = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)][:n_axes]
    return PrimitiveRecord(frame_id="base", direction=direction, compliant_axes=axes)


def test_axis_counts_that_change_are_named() -> None:
    # Pure logic: the chain replaced by a table of answers per window length.
    answers = {0.1: 2, 0.5: 1, 1.0: 1}

    def learn_at(params: LearningParams) -> PrimitiveRecord:
        assert params.stability_windows_s == ()  # the runs do not recurse
        return fake_record(DOWN, answers[params.window_s])

    params = LearningParams(stability_windows_s=(0.1, 0.2, 0.5, 1.0))
    stability = window_stability(learn_at, params, DOWN, 2, 50)
    assert [run.window_s for run in stability.runs] == [0.1, 0.2, 0.5, 1.0]
    assert not stability.axis_counts_agree
    assert not stability.stable
    assert stability.max_angle_deg == pytest.approx(0.0, abs=1e-9)
    warning = stability_warning(stability, params)
    assert warning.code == "window_unstable"
    assert "2 at 0.1 s, 2 at 0.2 s, 1 at 0.5 s, 1 at 1 s" in warning.message


def test_a_length_that_cannot_be_learned_is_recorded_not_compared() -> None:
    def learn_at(params: LearningParams) -> PrimitiveRecord:
        if params.window_s == 1.0:
            raise NoUsableWindowsError("d.mcap: shorter than one window (1.0 s)")
        return fake_record(DOWN, 1)

    params = LearningParams(stability_windows_s=(0.1, 1.0))
    stability = window_stability(learn_at, params, DOWN, 1, 20)
    assert stability.runs[-1].direction is None
    assert "shorter than one window" in stability.runs[-1].error
    assert stability.stable
    assert stability_warning(stability, params) is None


def test_the_stability_list_parses_from_text() -> None:
    assert LearningParams.model_validate(
        {"stability_windows_s": "0.1, 0.5"}
    ).stability_windows_s == (
        0.1,
        0.5,
    )
    assert LearningParams.model_validate({"stability_windows_s": ""}).stability_windows_s == ()
    with pytest.raises(ValueError, match="not in"):
        LearningParams(stability_windows_s=(0.0,))
