"""The simulated robot's F/T sensor and tool pose, one sample at a time, as CDR messages.

The readings mean what :class:`~services.sim.sensor.FtSensor` records in a demonstration
(and are made by the same pieces, :class:`~services.sim.sensor.ForceAverage` and
:func:`~services.sim.sensor.add_noise`): the force is the mean of ``qfrc_constraint`` of the
three slide joints over the physics steps since the previous sample (the force of the
environment on the tool, newtons, base frame, gravity-compensated by construction), plus the
configured offsets (bias, gravity residual, drift) and white noise, torque 0; the pose is
the tool centre at the sample instant plus white noise, orientation the identity (the tool
is a sphere on slide joints).

:class:`SensorStream` turns each sample into a ``geometry_msgs/WrenchStamped`` and a
``geometry_msgs/PoseStamped`` (CDR with the encapsulation header) stamped on the robot's
clock, ready for :class:`~services.robotbus.session.RmwPublisher`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cprim.pipeline.logs.ros2 import serialize_pose_stamped, serialize_wrench_stamped
from cprim.schemas.arrays import FloatArray
from cprim.services.errors import InvalidArgumentError
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import SensorParams
from cprim.services.sim.sensor import Drift, ForceAverage, add_noise, steps_per_sample

_ZERO_TORQUE_NM = np.zeros(3)
_IDENTITY_XYZW = np.array([0.0, 0.0, 0.0, 1.0])


@dataclass(frozen=True)
class StateMessages:
    """One sample of the robot's state, serialised.

    Attributes
    ----------
    stamp_ns
        Header stamp of both messages, nanoseconds on the robot's clock.
    wrench
        CDR of the ``WrenchStamped``.
    pose
        CDR of the ``PoseStamped``.
    """

    stamp_ns: int
    wrench: bytes
    pose: bytes


class SensorStream(ForceAverage):
    """Samples a cell's tool as the robot's F/T sensor and pose stream (module docstring).

    Call :meth:`accumulate` after every physics step and :meth:`sample` once per sample
    period; after the tool was put elsewhere (:meth:`Cell.reset`), call :meth:`restart` so
    that the next force is not a mean across the jump.

    Parameters
    ----------
    cell
        The cell to read; :meth:`attach` replaces it (a new scene).
    params
        Rate, noise and offsets; :meth:`retare` replaces them.
    frame_id
        The base frame, the messages' header ``frame_id``.
    rng
        Source of the noise (position noise, then force noise, then the drift's step, at
        each sample).

    Attributes
    ----------
    steps_per_sample
        Physics steps in one sample period.
    """

    def __init__(
        self, cell: Cell, params: SensorParams, frame_id: str, rng: np.random.Generator
    ) -> None:
        super().__init__(cell)
        self.params = params
        self.frame_id = frame_id
        self.steps_per_sample = steps_per_sample(params.rate_hz, cell.timestep_s)
        self._rng = rng
        self._drift = Drift(params)

    def attach(self, cell: Cell) -> None:
        """Read ``cell`` from now on (same time step), starting a new mean."""
        self.cell = cell
        self.restart()

    def retare(self, params: SensorParams) -> None:
        """Take these offsets and noise from now on, the drift from 0 (a demonstration starts).

        Raises
        ------
        InvalidArgumentError
            If ``params.rate_hz`` is not the rate the stream runs at.
        """
        if params.rate_hz != self.params.rate_hz:
            raise InvalidArgumentError(
                f"invalid sensor parameter rate_hz={params.rate_hz:g}: the robot samples at "
                f"{self.params.rate_hz:g} Hz"
            )
        self.params = params
        self._drift = Drift(params)

    def readings(self) -> tuple[FloatArray, FloatArray]:
        """Take one sample: measured tool centre (m) and force (N), base frame, shape (3,)."""
        position = self.cell.position_m.copy()
        position_m, force_n = add_noise(self.params, position, self.take_mean_n(), self._rng)
        return position_m, force_n + self._drift.take_n(self._rng)

    def sample(self, stamp_ns: int) -> StateMessages:
        """Take one sample and serialise it with the header stamp ``stamp_ns``."""
        position_m, force_n = self.readings()
        return StateMessages(
            stamp_ns=stamp_ns,
            wrench=serialize_wrench_stamped(stamp_ns, self.frame_id, force_n, _ZERO_TORQUE_NM),
            pose=serialize_pose_stamped(stamp_ns, self.frame_id, position_m, _IDENTITY_XYZW),
        )


__all__ = ["SensorStream", "StateMessages"]
