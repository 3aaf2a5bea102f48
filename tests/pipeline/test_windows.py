"""Windows: fixed where the tool moves, merged where it moves slowly, none in a pause."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from cprim.pipeline import learn
from cprim.pipeline.errors import NoMotionError, NoUsableWindowsError
from cprim.pipeline.geometry import angle_between_deg
from cprim.pipeline.windows import make_windows
from cprim.schemas import LearningParams

S = 1_000_000_000
X = (1.0, 0.0, 0.0)
DOWN = (0.0, 0.0, -1.0)
#: Pressing down on a table while sliding along x: normal force 5 N, friction 1.25 N.
CONTACT_N = (-1.25, 0.0, 5.0)
STILL = (0.0, 0.0, 0.0)


def scaled(vector: tuple[float, float, float], speed: float) -> tuple[float, ...]:
    return tuple(speed * v for v in vector)


def overlap_s(windows, start_s: float, end_s: float) -> np.ndarray:
    origin = windows.start_ns_total
    a = np.maximum((windows.start_ns - origin) / S, start_s)
    b = np.minimum((windows.end_ns - origin) / S, end_s)
    return np.maximum(b - a, 0.0)


def test_fast_motion_keeps_the_fixed_windows(path_demo) -> None:
    demo = path_demo([(4.0, scaled(X, 0.03), CONTACT_N)])
    windows = make_windows(demo, LearningParams())
    assert len(windows) == 20
    assert windows.n_dropped == 0
    assert np.all(windows.end_ns - windows.start_ns == S // 5)
    assert np.all(windows.start_ns[1:] == windows.end_ns[:-1])
    assert windows.rest_force_n.shape == (0, 3)
    # 6 mm per window against 0.05 mm of noise per axis: about 1 degree at most.
    assert np.all(angle_between_deg(windows.direction, np.array(X)) < 3.0)


def test_slow_steady_motion_keeps_most_of_its_motion(path_demo) -> None:
    # 1.5 mm/s: a 0.2 s window moves 0.3 mm, below min_displacement_m = 1 mm. Before
    # windows grew, every window of this demonstration was dropped.
    demo = path_demo([(10.0, scaled(X, 0.0015), CONTACT_N)], seed=3)
    params = LearningParams()
    windows = make_windows(demo, params)
    kept_s = float(np.sum(windows.end_ns - windows.start_ns)) / S
    assert kept_s >= 0.8 * 10.0
    assert len(windows) >= 8
    durations_s = (windows.end_ns - windows.start_ns) / S
    assert np.all(durations_s <= params.max_window_s + 1e-9)
    assert np.all(durations_s > params.window_s)  # fewer, longer windows
    assert np.all(windows.speed_m_s * durations_s >= params.min_displacement_m)
    assert np.all(angle_between_deg(windows.direction, np.array(X)) < 10.0)
    assert np.all(~windows.free_space)


def test_a_pause_gives_no_windows(path_demo) -> None:
    # 3 s of motion, a 2 s pause from 3.0 to 5.0 s, 3 s of motion; fast and slow.
    for speed in (0.03, 0.0015):
        demo = path_demo(
            [
                (3.0, scaled(X, speed), CONTACT_N),
                (2.0, STILL, CONTACT_N),
                (3.0, scaled(X, speed), CONTACT_N),
            ],
            seed=4,
        )
        params = LearningParams()
        windows = make_windows(demo, params)
        # A window may reach into the pause by less than one base window (its edges are not
        # on the pause's), never more.
        assert np.all(overlap_s(windows, 3.0, 5.0) < params.window_s + 1e-9), speed
        assert windows.n_dropped >= round((2.0 - 2 * params.window_s) / params.window_s)
        assert len(windows) >= (20 if speed > 0.01 else 3)


def test_a_pause_longer_than_the_longest_window_is_not_bridged(path_demo) -> None:
    # Slow motion on both sides of a 1.5 s pause: no window spans it.
    demo = path_demo(
        [
            (4.0, scaled(X, 0.0015), CONTACT_N),
            (1.5, STILL, CONTACT_N),
            (4.0, scaled(X, 0.0015), CONTACT_N),
        ],
        seed=5,
    )
    windows = make_windows(demo, LearningParams())
    assert np.all(overlap_s(windows, 4.0, 5.5) < 0.2 + 1e-9)


def test_force_at_rest_is_kept(path_demo) -> None:
    demo = path_demo([(2.0, STILL, (0.0, 0.0, 3.0)), (3.0, scaled(DOWN, 0.03), STILL)])
    windows = make_windows(demo, LearningParams())
    assert windows.n_dropped == windows.rest_force_n.shape[0] >= 9
    assert np.allclose(windows.rest_force_n.mean(axis=0), [0.0, 0.0, 3.0], atol=0.05)


def test_too_slow_for_the_longest_window_is_an_error_naming_the_parameters(path_demo) -> None:
    # 0.5 mm/s for 4 s: 2 mm in all, but never 1 mm within 1 s.
    demo = path_demo([(4.0, scaled(X, 0.0005), CONTACT_N)], position_noise_m=1e-5)
    with pytest.raises(NoUsableWindowsError, match=r"min_displacement_m.*max_window_s"):
        make_windows(demo, LearningParams())
    # A longer longest window keeps it.
    assert len(make_windows(demo, LearningParams(max_window_s=3.0))) >= 1


def test_no_motion_is_an_error(path_demo) -> None:
    demo = path_demo([(3.0, STILL, CONTACT_N)])
    with pytest.raises(NoMotionError, match="never moves"):
        make_windows(demo, LearningParams())


def test_a_window_longer_than_the_longest_is_used_unmerged(path_demo) -> None:
    demo = path_demo([(6.0, scaled(X, 0.03), CONTACT_N)])
    windows = make_windows(demo, LearningParams(window_s=2.0, max_window_s=1.0))
    assert len(windows) == 3
    assert np.all(windows.end_ns - windows.start_ns == 2 * S)


def test_slow_demonstrations_learn(path_demo) -> None:
    # Two slow slides along a table from perpendicular sides: learned, not dropped.
    demos = [
        path_demo([(10.0, scaled(X, 0.0015), CONTACT_N)], seed=6),
        path_demo([(10.0, (0.0, 0.0015, 0.0), (0.0, -1.25, 5.0))], seed=7),
    ]
    record = learn(demos)
    assert record.evidence.n_windows >= 16
    assert sum(d.n_dropped for d in record.evidence.demonstrations) <= 10


@seed(20261218)
# The fixture is a pure function: sharing it between examples is safe.
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    speeds=st.lists(st.sampled_from([0.0, 0.0005, 0.0015, 0.004, 0.03]), min_size=1, max_size=6),
    durations=st.lists(st.floats(0.3, 3.0), min_size=6, max_size=6),
    window_s=st.sampled_from([0.1, 0.2, 0.5]),
)
def test_windows_tile_the_recording(path_demo, speeds, durations, window_s) -> None:
    # Any mix of pauses, slow and fast pieces: windows are ordered and disjoint, whole
    # numbers of base windows no longer than the longest window, each moved enough, and
    # every base window is in a window or counted as dropped.
    pieces = [(d, scaled(X, v), CONTACT_N) for v, d in zip(speeds, durations, strict=False)]
    pieces.append((1.0, scaled(X, 0.03), CONTACT_N))  # it moves somewhere
    demo = path_demo(pieces, seed=1)
    params = LearningParams(window_s=window_s)
    windows = make_windows(demo, params)
    base_ns = round(window_s * 1e9)
    lengths = windows.end_ns - windows.start_ns
    assert np.all(windows.start_ns[1:] >= windows.end_ns[:-1])
    assert np.all(lengths % base_ns == 0)
    assert np.all(lengths <= max(round(params.max_window_s * 1e9), base_ns))
    assert np.all(windows.speed_m_s * lengths * 1e-9 >= params.min_displacement_m * (1 - 1e-9))
    total = (windows.end_ns_total - windows.start_ns_total) // base_ns
    assert int(lengths.sum() // base_ns) + windows.n_dropped == total
    assert windows.rest_force_n.shape == (windows.n_dropped, 3)
