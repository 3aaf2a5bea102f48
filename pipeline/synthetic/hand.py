"""A person's hand and wrist sensor over one demonstration, as time series.

Shared by the analytic teacher (:mod:`pipeline.synthetic.teacher`) and the MuJoCo cell's
teacher (:mod:`services.sim.teacher`), so that both teach alike; the values come from a
:class:`pipeline.synthetic.person.TeachingDraw`, the behaviours are these:

- the push's **magnitude** wanders slowly over ``[push_n, push_max_n]`` (a sum of 3
  sinusoids with periods of 1-3 s, scaled so that it reaches both ends), or is constant;
- **pauses** arrive as a Poisson process of ``pauses_per_s`` over the time the hand pushes
  (not while it pauses, so pauses never overlap); each lasts ``pause_s`` (uniform in the
  range) with the push at :data:`PAUSE_LEVEL` of its magnitude, pointing where it did, so a
  tool in contact stays in contact and nearly at rest;
- the **tremor** is a force ``tremor_n sin(2 pi tremor_hz t + phase)`` along the push
  direction; the hand never pulls against its own push (the push's length is clipped at 0,
  which only matters in a pause);
- the F/T **drift** is a random walk per axis whose standard deviation reaches ``drift_n``
  after :data:`DRIFT_HORIZON_S`; the **gravity residual** is a force along gravity (base
  ``-z``) of a signed size.

:class:`HandSchedule` holds one demonstration's series at the sample instants; the push is
held over each sample period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray

#: Share of the push's magnitude the hand keeps during a pause, uniform in this range.
PAUSE_LEVEL = (0.0, 0.2)
#: The F/T drift's random walk reaches its stated standard deviation after this, seconds.
DRIFT_HORIZON_S = 10.0
#: Gravity in the base frame (z up), a unit vector.
GRAVITY_DIRECTION = (0.0, 0.0, -1.0)
#: Sinusoids in a slow wave, and the range of their periods, seconds.
SLOW_TERMS = 3
SLOW_PERIOD_S = (1.0, 3.0)


def slow_sinusoids(t_s: FloatArray, rng: np.random.Generator) -> FloatArray:
    """A sum of :data:`SLOW_TERMS` sinusoids, periods in :data:`SLOW_PERIOD_S`, unscaled.

    Draws the periods, then the phases, then the weights (0.5-1) from ``rng``.

    Parameters
    ----------
    t_s
        Shape (N,): times, seconds.

    Returns
    -------
    numpy.ndarray
        Shape (N,): the sum (dimensionless; its peak is at most the sum of the weights).
    """
    periods_s = rng.uniform(*SLOW_PERIOD_S, size=SLOW_TERMS)
    phases = rng.uniform(0.0, 2.0 * math.pi, size=SLOW_TERMS)
    weights = rng.uniform(0.5, 1.0, size=SLOW_TERMS)
    wave: FloatArray = np.sin(2.0 * math.pi * t_s[:, None] / periods_s + phases) @ weights
    return wave


def push_magnitudes_n(
    t_s: FloatArray, low_n: float, high_n: float, rng: np.random.Generator
) -> FloatArray:
    """The push's magnitude at each time, newtons, shape (N,).

    Constant ``low_n`` (no draw) if ``high_n <= low_n``; otherwise a slow wave scaled to
    span exactly ``[low_n, high_n]`` over ``t_s``.
    """
    if high_n <= low_n:
        return np.full(len(t_s), low_n)
    wave = slow_sinusoids(t_s, rng)
    lowest, highest = float(np.min(wave)), float(np.max(wave))
    if highest - lowest <= 0.0:
        return np.full(len(t_s), 0.5 * (low_n + high_n))
    magnitude: FloatArray = low_n + (high_n - low_n) * (wave - lowest) / (highest - lowest)
    return magnitude


def pause_levels(
    t_s: FloatArray,
    pauses_per_s: float,
    pause_s: tuple[float, float],
    rng: np.random.Generator,
) -> FloatArray:
    """Share of its magnitude the hand pushes with at each time: 1, or less in a pause.

    Parameters
    ----------
    t_s
        Shape (N,): increasing times from 0, seconds.
    pauses_per_s
        Rate of the Poisson process of pauses over the pushing time, per second (0: none,
        and no draw).
    pause_s
        ``(low, high)``: the range a pause's length is drawn from, seconds.

    Returns
    -------
    numpy.ndarray
        Shape (N,): 1 outside pauses, the pause's level (:data:`PAUSE_LEVEL`) inside.
    """
    levels = np.ones(len(t_s))
    if pauses_per_s <= 0.0 or len(t_s) == 0:
        return levels
    end_s = float(t_s[-1])
    begin_s = float(rng.exponential(1.0 / pauses_per_s))
    while begin_s <= end_s:
        length_s = float(rng.uniform(*pause_s))
        level = float(rng.uniform(*PAUSE_LEVEL))
        levels[(t_s >= begin_s) & (t_s < begin_s + length_s)] = level
        begin_s += length_s + float(rng.exponential(1.0 / pauses_per_s))
    return levels


def tremor_force_n(
    t_s: FloatArray, amplitude_n: float, frequency_hz: float, rng: np.random.Generator
) -> FloatArray:
    """The hand's tremor along its push at each time, newtons, shape (N,).

    A sinusoid of ``amplitude_n`` at ``frequency_hz`` with a random phase (no draw and
    zeros if ``amplitude_n`` is 0).
    """
    if amplitude_n <= 0.0:
        return np.zeros(len(t_s))
    phase = float(rng.uniform(0.0, 2.0 * math.pi))
    tremor: FloatArray = amplitude_n * np.sin(2.0 * math.pi * frequency_hz * t_s + phase)
    return tremor


def drift_step_std_n(drift_n: float, rate_hz: float) -> float:
    """Standard deviation of one sample's step of the drift's random walk, newtons."""
    return drift_n / math.sqrt(DRIFT_HORIZON_S * rate_hz)


def drift_walk_n(
    count: int, rate_hz: float, drift_n: float, rng: np.random.Generator
) -> FloatArray:
    """The F/T drift at ``count`` samples from 0, newtons per axis, shape (count, 3).

    Zero at the first sample; zeros and no draw if ``drift_n`` is 0.
    """
    if drift_n <= 0.0 or count == 0:
        return np.zeros((count, 3))
    steps = rng.normal(0.0, drift_step_std_n(drift_n, rate_hz), size=(count, 3))
    steps[0] = 0.0
    walk: FloatArray = np.cumsum(steps, axis=0)
    return walk


def gravity_residual_vector_n(residual_n: float) -> FloatArray:
    """The gravity-compensation residual as a force, base frame, shape (3,), newtons."""
    return residual_n * np.array(GRAVITY_DIRECTION)


@dataclass(frozen=True)
class HandSchedule:
    """What the hand does at each sample of one demonstration.

    Attributes
    ----------
    direction
        Shape (N, 3): unit push direction (the desired one, deviated).
    magnitude_n
        Shape (N,): the push's magnitude outside pauses, newtons.
    level
        Shape (N,): share of the magnitude pushed: 1, or :data:`PAUSE_LEVEL` in a pause.
    tremor_n
        Shape (N,): the tremor's force along the push direction, newtons.
    speed_m_s
        Free-space speed outside pauses, m/s: the damping is ``magnitude_n / speed_m_s``.
    """

    direction: FloatArray
    magnitude_n: FloatArray
    level: FloatArray
    tremor_n: FloatArray
    speed_m_s: float

    @property
    def paused(self) -> npt.NDArray[np.bool_]:
        """Shape (N,), bool: whether the hand pauses at each sample."""
        paused: npt.NDArray[np.bool_] = self.level < 1.0
        return paused

    @property
    def damping_n_s_m(self) -> FloatArray:
        """Shape (N,): the hand's viscous damping, N s/m."""
        damping: FloatArray = self.magnitude_n / self.speed_m_s
        return damping

    def forces_n(self, sign: float = 1.0) -> FloatArray:
        """Shape (N, 3): the hand's force, newtons; ``sign=-1`` pushes the other way.

        The force along the push direction is ``magnitude * level + tremor``, at least 0.
        """
        length = np.maximum(self.magnitude_n * self.level + self.tremor_n, 0.0)
        push: FloatArray = self.direction * length[:, None]
        return push if sign == 1.0 else sign * push
