"""What a recording of a person's demonstration should show, measured on the recording.

Shared by the tests of the analytic teacher (``tests/pipeline/test_synthetic_person.py``)
and of the MuJoCo cell's teacher (``tests/services/sim/test_sim_person.py``): speeds over
0.2 s windows (the pose noise of 5e-5 m gives about 0.5 mm/s there), pauses as windows
slower than half the free-space speed, the force spectrum's peak, the offsets a free-space
recording reads.
"""

from __future__ import annotations

import math

import numpy as np

from cprim.pipeline.synthetic.hand import DRIFT_HORIZON_S, gravity_residual_vector_n
from cprim.pipeline.synthetic.person import TeachingDraw
from cprim.schemas import Demonstration

#: Speeds are measured over windows of this length, seconds.
WINDOW_S = 0.2
#: A window slower than this share of the free-space speed is a pause (a pause pushes with
#: at most 20 % of the magnitude, so it moves at most 20 % of the speed, plus the tremor's
#: half-wave).
PAUSE_SPEED_SHARE = 0.5
#: A pause shows as slow windows for at least this long (pauses last 0.3 s or more).
MIN_PAUSE_S = 0.15
#: In contact with a 45-degree wall (mu = 0.25, push error at most 20 degrees) the tool
#: slides at 0.20-0.53 of the free-space speed while the hand pushes, and at most
#: 0.2 * 0.53 = 0.11 of it in a pause: this share separates the two.
CONTACT_PAUSE_SPEED_SHARE = 0.15
#: On a 45-degree wall with mu = 0.25 and a push error of at most 20 degrees the contact
#: force is sqrt(1 + mu^2) cos(45 +- 20 degrees) of the push while sliding.
SLIDING_FORCE_SHARE = (
    math.sqrt(1.0 + 0.25**2) * math.cos(math.radians(65.0)),
    math.sqrt(1.0 + 0.25**2) * math.cos(math.radians(25.0)),
)


def rate_hz(demo: Demonstration) -> float:
    """The recording's sample rate, hertz."""
    return 1e9 / float(np.median(np.diff(demo.pose_t_ns)))


def window_speeds_m_s(demo: Demonstration) -> np.ndarray:
    """Speed over each window of :data:`WINDOW_S` starting at a sample, m/s, (N - w,)."""
    width = round(WINDOW_S * rate_hz(demo))
    travel = np.linalg.norm(demo.position_m[width:] - demo.position_m[:-width], axis=1)
    return travel / WINDOW_S


def centred_speeds_m_s(demo: Demonstration) -> np.ndarray:
    """:func:`window_speeds_m_s` at the sample in each window's middle; NaN at the ends."""
    speeds = window_speeds_m_s(demo)
    out = np.full(len(demo.position_m), np.nan)
    half = (len(out) - len(speeds)) // 2
    out[half : half + len(speeds)] = speeds
    return out


def pause_starts_s(demo: Demonstration, speed_m_s: float) -> tuple[list[float], float]:
    """Starts of the pauses a recording shows (s) and the time the hand was not pausing (s).

    A pause is a run of windows slower than :data:`PAUSE_SPEED_SHARE` of ``speed_m_s``
    lasting at least :data:`MIN_PAUSE_S`.
    """
    slow = window_speeds_m_s(demo) < PAUSE_SPEED_SHARE * speed_m_s
    period_s = 1.0 / rate_hz(demo)
    starts, paused_s, run = [], 0.0, 0
    for index, is_slow in enumerate([*slow.tolist(), False]):
        if is_slow:
            run += 1
            continue
        if run * period_s >= MIN_PAUSE_S:
            starts.append((index - run) * period_s)
            paused_s += run * period_s
        run = 0
    return starts, len(slow) * period_s - paused_s


def constant_offset_n(draw: TeachingDraw) -> np.ndarray:
    """The drawn constant part of the force reading in free space: bias plus residual."""
    return np.array(draw.ft_bias_n) + gravity_residual_vector_n(draw.gravity_residual_n)


def free_mean_std_n(draw: TeachingDraw, duration_s: float, samples: int) -> float:
    """Standard deviation per axis of the mean free-space force about the constant offset.

    The mean of a random walk with variance ``drift^2 t / 10 s`` over ``[0, T]`` has the
    variance ``drift^2 T / 30 s``; the white noise adds ``noise^2 / samples``.
    """
    variance = draw.ft_drift_n**2 * duration_s / (3.0 * DRIFT_HORIZON_S)
    return math.sqrt(variance + draw.force_noise_n**2 / samples)


def pushing_mask(demo: Demonstration, slower_m_s: float) -> np.ndarray:
    """Samples every window of :data:`WINDOW_S` containing them is faster than ``slower_m_s``.

    A pause of 0.3 s or more holds a whole window around each of its samples: none of its
    samples is in the mask.
    """
    fast = window_speeds_m_s(demo) > slower_m_s
    width = len(demo.position_m) - len(fast)
    padded = np.concatenate([np.zeros(width, bool), fast, np.zeros(width, bool)])
    views = np.lib.stride_tricks.sliding_window_view(padded, width + 1)
    mask: np.ndarray = views.all(axis=1)[: len(demo.position_m)]
    return mask


def spectrum_peak_hz(
    force_n: np.ndarray, t_s: np.ndarray, above_hz: float, below_hz: float
) -> float:
    """Frequency of the largest peak of the force's power spectrum in ``(above, below)`` Hz.

    The samples need not be evenly spaced (a mask of a recording): the power at ``f`` is
    ``sum over axes |sum_k (F_k - mean) exp(-2 pi i f t_k)|^2``, on a 0.02 Hz grid.
    """
    centred = force_n - force_n.mean(axis=0)
    frequencies = np.arange(above_hz, below_hz, 0.02)
    phasors = np.exp(-2j * math.pi * np.outer(frequencies, t_s))
    power = (np.abs(phasors @ centred) ** 2).sum(axis=1)
    return float(frequencies[np.argmax(power)])


def longest_run(mask: np.ndarray) -> slice:
    """The longest run of ``True`` in a boolean array, as a slice."""
    best, begin = slice(0, 0), None
    for index, value in enumerate([*mask.tolist(), False]):
        if value and begin is None:
            begin = index
        elif not value and begin is not None:
            if index - begin > best.stop - best.start:
                best = slice(begin, index)
            begin = None
    return best
