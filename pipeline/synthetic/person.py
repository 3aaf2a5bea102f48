"""How a simulated person teaches: one parameter set for every simulated teacher.

The analytic teacher (:mod:`pipeline.synthetic.teacher`) and the MuJoCo cell's teacher
(:mod:`services.sim.teacher`) both take a :class:`TeachingStyle`: ranges from which each
demonstration draws its own values (:meth:`TeachingStyle.draw`), as one person differs from
one demonstration to the next. Two presets:

- :data:`HUMAN`, the default of every benchmark: a person's teaching error as the paper
  models it, and the signals a hand-held tool with a real wrist F/T sensor gives;
- :data:`PRECISE`, the teacher the benchmarks used before (a few degrees of error, a clean
  sensor), kept for comparison.

The values of :data:`HUMAN`, and why:

``wander_deg`` 8-12, ``bias_deg`` 5-10, ``max_error_deg`` 20
    The paper (Sec. III-IV) takes alpha = 20 degrees as the largest human error and a
    variance sigma = 0.03 rad^2 (a standard deviation of 9.9 degrees). A slow wander with a
    peak of 8-12 degrees (a sum of sinusoids with periods of 1-3 s, RMS about 0.55 of the
    peak: 4.4-6.6 degrees) and a per-demonstration bias of 5-10 degrees (RMS 7.6) give an
    error of RMS about 9.5 degrees per sample, the paper's sigma; their sum is capped at
    alpha. A random bias averages down only as 1/sqrt(n): the best possible median
    direction error is then about 5.2 / 3.3 / 2.3 degrees for 2 / 4 / 8 demonstrations.
``push_n`` 3-12, varying within a demonstration
    The paper's teachers push with 5-10 N; people press harder and lighter within one
    stroke. The magnitude wanders over the range with periods of 1-3 s.
``speed_m_s`` 0.01-0.05 (free-space speed the hand's damping allows)
    docs/architecture.md#the-simulated-cell: sliding at a few cm/s; a careful person goes
    down to 1 cm/s; above 0.1 m/s the cell's soft contact lifts off.
``pauses_per_s`` 0.15, ``pause_s`` 0.3-1.0
    A person stops now and then to look (about one pause in 6-7 s), for a fraction of a
    second, without letting go: the push drops to 0-20 % of its magnitude.
``tremor_n`` 0.2-0.5 at ``tremor_hz`` 8-12
    Physiological hand tremor is 8-12 Hz; through a held tool it is a few tenths of a
    newton.
``approach_m`` 0.02-0.04, ``retreat_m`` 0.02-0.04
    A recording starts before contact (the hand brings the tool down through free space
    onto the surface) and ends after it (the tool is lifted off and away): both are inside
    the same recording, as a teach button pressed early and released late makes them.
``ft_bias_n`` 0.3, ``ft_drift_n`` 0.2
    A wrist F/T sensor tared before teaching still reads a bias of a few tenths of a newton
    per axis (standard deviation 0.3 N here), and drifts with temperature by about 0.1-0.3 N
    over a minute (a random walk reaching 0.2 N standard deviation per axis in 10 s).
``gravity_residual_n`` 0.5
    Gravity compensation with a tool mass a few percent off (1-2 kg tools: 0.2-0.6 N)
    leaves a force along gravity, uniform in [-0.5, 0.5] N, constant in the base frame for
    a tool that does not turn.
``force_noise_n`` 0.1, ``position_noise_m`` 5e-5
    White noise of the F/T reading and of the tool pose (kinematics or a tracker), per
    axis, as the cell's sensor had.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field

FiniteFloat = Annotated[float, Field(allow_inf_nan=False, ge=0.0)]


def _ordered(value: tuple[float, float]) -> tuple[float, float]:
    if value[0] > value[1]:
        raise ValueError(f"range {list(value)} has its low end above its high end")
    return value


#: A closed range ``(low, high)`` a demonstration draws a value from, uniformly.
Range = Annotated[tuple[FiniteFloat, FiniteFloat], AfterValidator(_ordered)]


@dataclass(frozen=True)
class TeachingDraw:
    """The values of one demonstration, drawn from a :class:`TeachingStyle`.

    The time series they shape (the wander's sinusoids, the pause times, the tremor's
    phase, the drift's random walk) are drawn by the teacher that uses them.
    """

    wander_deg: float
    bias_deg: float
    max_error_deg: float
    push_n: tuple[float, float]
    speed_m_s: float
    pauses_per_s: float
    pause_s: tuple[float, float]
    tremor_n: float
    tremor_hz: float
    approach_m: float
    retreat_m: float
    ft_bias_n: tuple[float, float, float]
    ft_drift_n: float
    gravity_residual_n: float
    force_noise_n: float
    position_noise_m: float

    def hand_fields(self) -> dict[str, Any]:
        """The draw as the fields of a teacher's hand (both simulated teachers name them so).

        ``push_n`` is the low end of the push and ``push_max_n`` its high end (``None`` for a
        constant push); ``deviation_deg`` is the wander.
        """
        low_n, high_n = self.push_n
        return {
            "push_n": low_n,
            "push_max_n": high_n if high_n > low_n else None,
            "speed_m_s": self.speed_m_s,
            "deviation_deg": self.wander_deg,
            "bias_deg": self.bias_deg,
            "max_error_deg": self.max_error_deg,
            "pauses_per_s": self.pauses_per_s,
            "pause_s": self.pause_s,
            "tremor_n": self.tremor_n,
            "tremor_hz": self.tremor_hz,
            "approach_m": self.approach_m,
            "retreat_m": self.retreat_m,
        }

    def sensor_fields(self) -> dict[str, Any]:
        """The draw as the fields of the F/T sensor and pose stream that read the hand."""
        return {
            "force_noise_n": self.force_noise_n,
            "force_bias_n": self.ft_bias_n,
            "position_noise_m": self.position_noise_m,
            "force_drift_n": self.ft_drift_n,
            "gravity_residual_n": self.gravity_residual_n,
        }


class TeachingStyle(BaseModel):
    """Ranges of a person's teaching; see the module docstring for the values and why.

    Attributes
    ----------
    name
        The preset's name (``human``, ``precise``) or a label of one's own.
    wander_deg
        Peak of the slow wander of the push direction, degrees.
    bias_deg
        Constant deviation of the push direction in one demonstration, degrees.
    max_error_deg
        Cap of wander plus bias, degrees (the paper's alpha).
    push_n
        Magnitude of the push, newtons. With ``push_varies`` it wanders over the whole
        range within a demonstration; otherwise one value is drawn per demonstration.
    push_varies
        Whether the push magnitude varies within a demonstration.
    speed_m_s
        Free-space speed of the hand (its damping is push / speed), m/s.
    pauses_per_s
        Expected pauses per second of demonstration (a Poisson process).
    pause_s
        Length of a pause, seconds.
    tremor_n
        Amplitude of the hand tremor, newtons.
    tremor_hz
        Frequency of the hand tremor, hertz.
    approach_m
        Free-space approach onto the start point before contact, metres (0: starts there).
    retreat_m
        Free-space lift-off after the end, metres (0: none).
    ft_bias_n
        Standard deviation of the constant F/T bias per axis, newtons.
    ft_drift_n
        Standard deviation per axis of the F/T drift after 10 s (a random walk), newtons.
    gravity_residual_n
        Bound of the gravity-compensation residual along gravity, newtons.
    force_noise_n, position_noise_m
        White noise of the force (N) and position (m) readings, per axis.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(min_length=1)
    wander_deg: Range
    bias_deg: Range
    max_error_deg: FiniteFloat = Field(20.0, gt=0.0, lt=90.0)
    push_n: Range
    push_varies: bool
    speed_m_s: Range
    pauses_per_s: FiniteFloat = 0.0
    pause_s: Range = (0.3, 1.0)
    tremor_n: Range = (0.0, 0.0)
    tremor_hz: Range = (8.0, 12.0)
    approach_m: Range = (0.0, 0.0)
    retreat_m: Range = (0.0, 0.0)
    ft_bias_n: FiniteFloat = 0.0
    ft_drift_n: FiniteFloat = 0.0
    gravity_residual_n: FiniteFloat = 0.0
    force_noise_n: FiniteFloat = 0.1
    position_noise_m: FiniteFloat = 5e-5

    def draw(self, rng: np.random.Generator) -> TeachingDraw:
        """The values of one demonstration, each uniform in its range (bias: normal)."""

        def uniform(span: tuple[float, float]) -> float:
            return float(rng.uniform(*span))

        push = (uniform(self.push_n),) * 2
        if self.push_varies:
            push = self.push_n
        bias = rng.normal(0.0, self.ft_bias_n, size=3) if self.ft_bias_n > 0 else np.zeros(3)
        return TeachingDraw(
            wander_deg=uniform(self.wander_deg),
            bias_deg=uniform(self.bias_deg),
            max_error_deg=self.max_error_deg,
            push_n=(float(push[0]), float(push[1])),
            speed_m_s=uniform(self.speed_m_s),
            pauses_per_s=self.pauses_per_s,
            pause_s=self.pause_s,
            tremor_n=uniform(self.tremor_n),
            tremor_hz=uniform(self.tremor_hz),
            approach_m=uniform(self.approach_m),
            retreat_m=uniform(self.retreat_m),
            ft_bias_n=(float(bias[0]), float(bias[1]), float(bias[2])),
            ft_drift_n=self.ft_drift_n,
            gravity_residual_n=float(
                rng.uniform(-self.gravity_residual_n, self.gravity_residual_n)
            ),
            force_noise_n=self.force_noise_n,
            position_noise_m=self.position_noise_m,
        )


HUMAN = TeachingStyle(
    name="human",
    wander_deg=(8.0, 12.0),
    bias_deg=(5.0, 10.0),
    max_error_deg=20.0,
    push_n=(3.0, 12.0),
    push_varies=True,
    speed_m_s=(0.01, 0.05),
    pauses_per_s=0.15,
    pause_s=(0.3, 1.0),
    tremor_n=(0.2, 0.5),
    tremor_hz=(8.0, 12.0),
    approach_m=(0.02, 0.04),
    retreat_m=(0.02, 0.04),
    ft_bias_n=0.3,
    ft_drift_n=0.2,
    gravity_residual_n=0.5,
)
"""A person teaching by hand with a wrist F/T sensor: the default of every benchmark."""

PRECISE = TeachingStyle(
    name="precise",
    wander_deg=(2.0, 6.0),
    bias_deg=(0.0, 4.0),
    max_error_deg=20.0,
    push_n=(5.0, 10.0),
    push_varies=False,
    speed_m_s=(0.04, 0.06),
)
"""The benchmarks' earlier teacher: a few degrees of error, constant push, clean sensor."""

#: The presets by name, for ``--teacher``.
STYLES: dict[str, TeachingStyle] = {style.name: style for style in (HUMAN, PRECISE)}


def teaching_style(name: str) -> TeachingStyle:
    """The preset called ``name``.

    Raises
    ------
    KeyError
        With the known names, if there is no such preset.
    """
    try:
        return STYLES[name]
    except KeyError:
        raise KeyError(f"unknown teacher {name!r}; known: {', '.join(STYLES)}") from None
