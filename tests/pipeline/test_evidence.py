"""Warnings a person can act on: outlier spans, pauses, contact force missing or biased."""

from __future__ import annotations

import re

import numpy as np

from cprim.pipeline import learn
from cprim.pipeline.synthetic import Teacher
from cprim.pipeline.synthetic.sets import free_space_set, funnel_set, wall_slide_set
from cprim.schemas import LearningParams

DOWN_3CM = (0.0, 0.0, -0.03)
#: A return stroke: back up and out, about 110 degrees from the motion. (An exact reversal,
#: 180 degrees from the projection centre, projects to a polygon covering the whole disc.)
BACK_3CM = (0.028, 0.0, 0.01)
FREE = (0.0, 0.0, 0.0)


def warnings_of(record, code: str) -> list[str]:
    return [w.message for w in record.evidence.warnings if w.code == code]


def test_outlier_windows_are_named_with_their_spans(path_demo) -> None:
    # Demonstration 1 goes down but is pulled back up by the hand at 2.0-2.6 s and 3.0-3.2 s:
    # 4 of its 20 windows, far below the 50 % that makes a demonstration disagree.
    strokes = path_demo(
        [
            (2.0, DOWN_3CM, FREE),
            (0.6, BACK_3CM, FREE),
            (0.4, DOWN_3CM, FREE),
            (0.2, BACK_3CM, FREE),
            (0.8, DOWN_3CM, FREE),
        ],
        source="strokes",
    )
    clean = path_demo([(4.0, DOWN_3CM, FREE)], seed=1, source="clean")
    record = learn([strokes, clean])
    # The strokes back are phases of their own (pipeline.phases): cut, and named.
    (message,) = warnings_of(record, "phases_cut")
    assert message.startswith("strokes: learned from 0.00-4.00 s; cut 2.00-2.60 s")
    assert "3.00-3.20 s" in message
    assert not warnings_of(record, "demonstration_disagrees")


def test_a_demonstration_mostly_out_gets_both_warnings() -> None:
    demos = [*funnel_set([0, 90, 180]), *wall_slide_set(1)]
    record = learn(demos)
    assert len(warnings_of(record, "demonstration_disagrees")) == 1
    outliers = [m for m in warnings_of(record, "outlier_windows") if "demonstration 4" in m]
    assert len(outliers) == 1
    assert re.search(r"at \d+\.\d-\d+\.\d s", outliers[0])


def test_light_pushes_are_warned_about_with_both_causes() -> None:
    # A 1.5 N push slides along the wall with a normal force near 1 N, below 2 N.
    light = learn(wall_slide_set(2, teacher=Teacher(push_n=1.5)))
    messages = warnings_of(light, "no_contact")
    assert len(messages) == 2
    assert "too light" in messages[0]
    assert "gravity compensation" in messages[0]
    assert not warnings_of(learn(wall_slide_set(2)), "no_contact")


def test_a_force_at_rest_is_reported_as_a_bias(path_demo) -> None:
    # 2 s at rest reading 3 N up, then 3 s down through free space with the same bias.
    biased = [
        path_demo([(2.0, FREE, (0.0, 0.0, 3.0)), (3.0, DOWN_3CM, (0.0, 0.0, 3.0))], seed=s)
        for s in (1, 2)
    ]
    messages = warnings_of(learn(biased), "force_at_rest")
    assert len(messages) == 2
    magnitude = float(re.search(r"\|F\| (\d+\.\d+) N", messages[0]).group(1))
    assert abs(magnitude - 3.0) < 0.1
    assert "uncompensated bias" in messages[0]
    unbiased = [path_demo([(2.0, FREE, FREE), (3.0, DOWN_3CM, FREE)], seed=s) for s in (1, 2)]
    assert not warnings_of(learn(unbiased), "force_at_rest")


def test_a_short_stop_pressing_at_the_end_is_not_a_bias() -> None:
    # The synthetic teacher stops after sticking 0.5 s at the bottom, pressing 7 N.
    record = learn(funnel_set([0, 90]))
    assert not warnings_of(record, "force_at_rest")
    assert not warnings_of(record, "outlier_windows")


def test_single_approach_does_not_need_contact() -> None:
    # Free space: no window is in contact, and both demonstrations go straight down.
    record = learn(free_space_set(2))
    assert warnings_of(record, "single_approach")
    assert np.all([d.n_free_space == d.n_windows for d in record.evidence.demonstrations])


def test_dropped_windows_name_the_parameters(path_demo) -> None:
    # 2 s of motion and a 6 s pause.
    demos = [
        path_demo([(2.0, DOWN_3CM, FREE), (6.0, FREE, FREE)], seed=s, source=f"d{s}")
        for s in (1, 2)
    ]
    messages = warnings_of(learn(demos), "windows_dropped")
    assert len(messages) == 2
    assert "window_s = 0.2 s" in messages[0]
    assert "min_displacement_m = 1 mm" in messages[0]
    assert "max_window_s = 1 s" in messages[0]
    assert "pauses" not in messages[0]


def test_windows_dropped_counts_base_windows_of_merged_demonstrations(path_demo) -> None:
    # 1.5 mm/s steadily: long windows, hardly anything dropped, so no warning.
    slow = [path_demo([(10.0, (0.0, 0.0, -0.0015), FREE)], seed=s, source=f"s{s}") for s in (1, 2)]
    record = learn(slow, LearningParams())
    assert not warnings_of(record, "windows_dropped")
    assert record.evidence.n_windows >= 16
