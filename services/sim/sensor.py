"""The simulated F/T sensor and tool-pose stream of the cell.

:class:`FtSensor` samples the cell at ``rate_hz``: the pose is the tool centre at the
sample instant, the force the mean of ``qfrc_constraint`` of the three slide joints over the
physics steps since the previous sample (a box anti-aliasing filter, as a real sensor's
decimation filter). That is the force of the environment on the tool, in the base frame,
and gravity-compensated by construction (``gravcomp="1"``) — the project's convention:
while sliding, ``|F_t| = mu |F_n|`` and ``F_t`` opposes the motion.
:meth:`FtSensor.demonstration` adds the configured offsets and white noise (:func:`add_noise`:
the bias, the gravity-compensation residual along base ``-z``; then the random-walk drift,
:func:`pipeline.synthetic.hand.drift_walk_n`, from 0 at the demonstration's first sample)
and returns a :class:`schemas.Demonstration` on one clock, integer nanoseconds from 0. The
simulated robot streams the same readings one sample at a time
(:mod:`services.sim.streaming`), through the same :class:`ForceAverage`, :func:`add_noise`
and :class:`Drift`.
"""

from __future__ import annotations

import numpy as np

from cprim.pipeline.synthetic.hand import drift_step_std_n, drift_walk_n, gravity_residual_vector_n
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.services.errors import InvalidArgumentError
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import SensorParams


def steps_per_sample(rate_hz: float, timestep_s: float) -> int:
    """Physics steps in one sample period.

    Raises
    ------
    InvalidArgumentError
        If ``1 / rate_hz`` is not a whole number (at least 1) of time steps.
    """
    ratio = 1.0 / (rate_hz * timestep_s)
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > 1e-6 * max(1.0, ratio):
        raise InvalidArgumentError(
            f"invalid sensor parameter rate_hz={rate_hz:g}: the sample period "
            f"{1e3 / rate_hz:g} ms must be a whole number of time steps of "
            f"{1e3 * timestep_s:g} ms"
        )
    return steps


class ForceAverage:
    """The mean contact force on a cell's tool over the physics steps since the last take.

    The box anti-aliasing filter of the module docstring, shared by :class:`FtSensor` and
    the streaming sensor of the simulated robot (:mod:`services.sim.streaming`).

    Parameters
    ----------
    cell
        The cell to read (``contact_force_n``: newtons, base frame).
    """

    def __init__(self, cell: Cell) -> None:
        self.cell = cell
        self._force_sum_n = np.zeros(3)
        self._steps = 0

    def accumulate(self) -> None:
        """Add the current contact force to the running mean (call after every step)."""
        self._force_sum_n += self.cell.contact_force_n
        self._steps += 1

    def take_mean_n(self) -> FloatArray:
        """The mean force since the last take (the current force if no step), and restart.

        Returns
        -------
        numpy.ndarray
            Shape (3,), a new array: newtons, base frame.
        """
        if self._steps:
            mean: FloatArray = self._force_sum_n / self._steps
        else:
            mean = self.cell.contact_force_n.copy()
        self.restart()
        return mean

    def restart(self) -> None:
        """Forget the steps so far (after the tool was put somewhere else)."""
        self._force_sum_n[:] = 0.0
        self._steps = 0


def add_noise(
    params: SensorParams, position_m: FloatArray, force_n: FloatArray, rng: np.random.Generator
) -> tuple[FloatArray, FloatArray]:
    """The sensor's readings of true positions and forces: white noise and constant offsets.

    The offsets are the force bias and the gravity-compensation residual (not the drift:
    :class:`Drift`, :func:`pipeline.synthetic.hand.drift_walk_n`).

    Parameters
    ----------
    params
        Noise and offsets.
    position_m, force_n
        Shape (3,) or (K, 3): true tool centres (m) and contact forces (N), base frame.
    rng
        Source of the noise: the position noise is drawn first, then the force noise.

    Returns
    -------
    tuple of numpy.ndarray
        New arrays of the same shapes: measured positions (m) and forces (N).
    """
    position = position_m + rng.normal(0.0, params.position_noise_m, position_m.shape)
    offset_n = np.asarray(params.force_bias_n) + gravity_residual_vector_n(
        params.gravity_residual_n
    )
    force = force_n + offset_n + rng.normal(0.0, params.force_noise_n, force_n.shape)
    return position, force


class Drift:
    """The force reading's random-walk drift, one sample at a time.

    :class:`FtSensor` draws a whole demonstration's at once instead
    (:func:`pipeline.synthetic.hand.drift_walk_n`).

    Parameters
    ----------
    params
        ``force_drift_n`` and ``rate_hz``.
    """

    def __init__(self, params: SensorParams) -> None:
        self.step_std_n = drift_step_std_n(params.force_drift_n, params.rate_hz)
        self.value_n = np.zeros(3)

    def take_n(self, rng: np.random.Generator) -> FloatArray:
        """The drift at this sample (newtons, shape (3,)), then one step (no draw if off)."""
        value = self.value_n.copy()
        if self.step_std_n > 0.0:
            self.value_n = self.value_n + rng.normal(0.0, self.step_std_n, 3)
        return value


class FtSensor(ForceAverage):
    """Records the pose and the contact force of a cell's tool (see the module docstring).

    Parameters
    ----------
    cell
        The cell to read.
    params
        Rate, noise and bias.
    capacity
        Most samples that will be taken.
    """

    def __init__(self, cell: Cell, params: SensorParams, capacity: int) -> None:
        super().__init__(cell)
        self.params = params
        self.steps_per_sample = steps_per_sample(params.rate_hz, cell.timestep_s)
        self._time_s = np.empty(capacity)
        self._position_m = np.empty((capacity, 3))
        self._force_n = np.empty((capacity, 3))
        self.count = 0

    def take_sample(self) -> None:
        """Store one sample: the pose now and the mean force since the previous sample."""
        index = self.count
        self._time_s[index] = self.cell.time_s
        self._position_m[index] = self.cell.position_m
        self._force_n[index] = self.take_mean_n()
        self.count += 1

    @property
    def position_m(self) -> FloatArray:
        """Noise-free tool centres of the samples so far, (K, 3), metres."""
        return self._position_m[: self.count]

    @property
    def force_n(self) -> FloatArray:
        """Noise-free contact forces of the samples so far, (K, 3), newtons."""
        return self._force_n[: self.count]

    def demonstration(
        self, rng: np.random.Generator, *, source: str, frame_id: str
    ) -> Demonstration:
        """The samples so far as a demonstration, with the sensor's bias and noise.

        Parameters
        ----------
        rng
            Source of the noise: position noise first, then force noise, then the drift.
        source, frame_id
            Labels of the demonstration.
        """
        count = self.count
        position, force = add_noise(self.params, self.position_m, self.force_n, rng)
        force += drift_walk_n(count, self.params.rate_hz, self.params.force_drift_n, rng)
        t_ns = np.round(self._time_s[:count] * 1e9).astype(np.int64)
        t_ns -= t_ns[0]
        return Demonstration(
            frame_id=frame_id,
            source=source,
            pose_t_ns=t_ns,
            position_m=position,
            wrench_t_ns=t_ns.copy(),
            force_n=force,
        )


def mean_force_n(force_n: FloatArray) -> float:
    """Mean magnitude of a force stream, newtons (0 for an empty one)."""
    if len(force_n) == 0:
        return 0.0
    return float(np.mean(np.linalg.norm(force_n, axis=1)))


def path_length_m(position_m: FloatArray) -> float:
    """Length of a polyline of positions, metres."""
    if len(position_m) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(position_m, axis=0), axis=1)))


__all__ = [
    "Drift",
    "ForceAverage",
    "FtSensor",
    "add_noise",
    "mean_force_n",
    "path_length_m",
    "steps_per_sample",
]
