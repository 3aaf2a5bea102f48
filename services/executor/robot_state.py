"""The latest state of a robot from its Zenoh streams, for the executor's loop.

:class:`StateListener` subscribes to ``subscribe_key(robot, WRENCH)`` and
``subscribe_key(robot, POSE)``. Each sample is decoded on Zenoh's threads and kept under a
lock; a condition wakes the loop at every pose. Samples that do not decode are counted
(:attr:`StateListener.decode_errors`), not fatal. What the loop reads
(:meth:`StateListener.wait_state`) is a :class:`RobotState`:

- the latest pose (stamps on the robot's clock, nanoseconds; base frame);
- the velocity: the least-squares slope of the positions over the last
  ``velocity_window_s`` (80 ms: about 9 poses at 100 Hz, so 0.05 mm of position noise
  gives about 0.7 mm/s per axis, well under the stall rule's 3 mm/s);
- the force: the largest wrench since the previous read, so that the force limit sees a
  peak between two poses; the torque (about the tool origin) likewise, the largest since the
  previous read (for the 6-D torque limit);
- the angular velocity: the least-squares slope of the rotation vectors
  ``log(q_i q_last^-1)`` (base frame) over the same window, ``omega`` for a constant turn
  ``q(t) = exp(omega t) q_0``.

Whether the state is stale is judged on this machine's monotonic clock by the arrival of
the samples (:meth:`StateListener.stale`), not by their stamps.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import zenoh

from cprim.schemas.arrays import FloatArray
from cprim.services.robotbus import pose_law
from cprim.services.robotbus.errors import BadMessageError
from cprim.services.robotbus.keys import POSE, WRENCH, subscribe_key
from cprim.services.robotbus.messages import decode_pose, decode_wrench

_NS = 1e-9


@dataclass(frozen=True)
class RobotState:
    """The robot's latest state, base frame.

    Attributes
    ----------
    seq
        Poses received so far (tells a new pose from the previous one).
    stamp_ns
        The pose's header stamp, nanoseconds on the robot's clock.
    frame_id
        The pose's header frame.
    position_m, orientation_xyzw
        Shape (3,) and (4,): tool position (m) and orientation (unit quaternion).
    velocity_m_s
        Shape (3,): estimated velocity (module docstring), m/s.
    force_n
        Shape (3,): the largest measured force since the previous pose, newtons.
    torque_nm
        Shape (3,): the largest measured torque (about the tool origin) since the previous
        pose, N m.
    angular_velocity_rad_s
        Shape (3,): estimated angular velocity, base frame, rad/s.
    """

    seq: int
    stamp_ns: int
    frame_id: str
    position_m: FloatArray
    orientation_xyzw: FloatArray
    velocity_m_s: FloatArray
    force_n: FloatArray
    torque_nm: FloatArray = field(default_factory=lambda: np.zeros(3))
    angular_velocity_rad_s: FloatArray = field(default_factory=lambda: np.zeros(3))


def velocity_fit(times_s: FloatArray, positions_m: FloatArray) -> FloatArray:
    """The least-squares velocity of ``positions_m`` (N, 3) over ``times_s`` (zeros if N < 2)."""
    if len(times_s) < 2:
        return np.zeros(3)
    centred = times_s - times_s.mean()
    spread = float(centred @ centred)
    if spread <= 0.0:
        return np.zeros(3)
    slope: FloatArray = centred @ (positions_m - positions_m.mean(axis=0)) / spread
    return slope


def angular_velocity_fit(times_s: FloatArray, orientations_xyzw: FloatArray) -> FloatArray:
    """The least-squares angular velocity of ``orientations_xyzw`` (N, 4) over ``times_s``.

    The slope of ``log(q_i q_last^-1)`` (rotation vectors, base frame, radians); zeros if
    N < 2 or an orientation is not a unit quaternion (a pose stream without orientation).
    """
    if len(times_s) < 2:
        return np.zeros(3)
    try:
        last_inv = pose_law.conjugate(pose_law.unit_quaternion(orientations_xyzw[-1]))
        turns = np.array(
            [
                pose_law.log(pose_law.multiply(pose_law.unit_quaternion(q), last_inv))
                for q in orientations_xyzw
            ]
        )
    except ValueError:
        return np.zeros(3)
    return velocity_fit(times_s, turns)


class StateListener:
    """The latest wrench and pose of one robot (see the module docstring).

    Parameters
    ----------
    session
        An open Zenoh session that reaches the robot.
    robot
        The robot's name (its namespace).
    where
        How to name the session's endpoints in messages.
    velocity_window_s
        Time span of poses the velocity is fitted over, seconds.
    """

    def __init__(
        self,
        session: zenoh.Session,
        robot: str,
        *,
        where: str = "the robot bus",
        velocity_window_s: float = 0.08,
    ) -> None:
        self.robot = robot
        self.where = where
        self.velocity_window_s = velocity_window_s
        self._cond = threading.Condition(threading.Lock())
        self._poses: deque[tuple[int, tuple[float, ...]]] = deque(maxlen=64)
        self._pose_frame = ""
        self._pose_seq = 0
        self._pose_at = 0.0
        self._wrench_at = 0.0
        self._force: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._peak: tuple[float, float, float] | None = None
        self._torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._peak_torque: tuple[float, float, float] | None = None
        self.decode_errors = 0
        self._subscribers = [
            session.declare_subscriber(subscribe_key(robot, WRENCH), self._on_wrench),
            session.declare_subscriber(subscribe_key(robot, POSE), self._on_pose),
        ]

    def close(self) -> None:
        """Undeclare the subscribers."""
        for subscriber in self._subscribers:
            subscriber.undeclare()  # type: ignore[no-untyped-call]
        self._subscribers = []

    # Zenoh's threads ------------------------------------------------------------------
    def _on_wrench(self, sample: zenoh.Sample) -> None:
        try:
            fx, fy, fz, tx, ty, tz = decode_wrench(sample.payload.to_bytes()).values[:6]
        except BadMessageError:
            with self._cond:
                self.decode_errors += 1
            return
        with self._cond:
            self._force = (fx, fy, fz)
            self._wrench_at = time.monotonic()
            peak = self._peak
            if peak is None or fx * fx + fy * fy + fz * fz > sum(v * v for v in peak):
                self._peak = (fx, fy, fz)
            self._torque = (tx, ty, tz)
            turn = self._peak_torque
            if turn is None or tx * tx + ty * ty + tz * tz > sum(v * v for v in turn):
                self._peak_torque = (tx, ty, tz)

    def _on_pose(self, sample: zenoh.Sample) -> None:
        try:
            decoded = decode_pose(sample.payload.to_bytes())
        except BadMessageError:
            with self._cond:
                self.decode_errors += 1
            return
        with self._cond:
            self._poses.append((decoded.stamp_ns, decoded.values))
            self._pose_frame = decoded.frame_id
            self._pose_seq += 1
            self._pose_at = time.monotonic()
            self._cond.notify_all()

    # The loop's thread ----------------------------------------------------------------
    def _snapshot(self, since_ns: int) -> RobotState:
        # Called with the lock held.
        stamp_ns, values = self._poses[-1]
        first_ns = max(since_ns, stamp_ns - round(self.velocity_window_s * 1e9))
        window = [(s, v) for s, v in self._poses if s >= first_ns]
        force = self._peak if self._peak is not None else self._force
        torque = self._peak_torque if self._peak_torque is not None else self._torque
        self._peak = self._peak_torque = None
        times = np.array([(s - stamp_ns) * _NS for s, _ in window])
        positions = np.array([v[:3] for _, v in window]).reshape(-1, 3)
        orientations = np.array([v[3:7] for _, v in window]).reshape(-1, 4)
        return RobotState(
            seq=self._pose_seq,
            stamp_ns=stamp_ns,
            frame_id=self._pose_frame,
            position_m=np.array(values[:3]),
            orientation_xyzw=np.array(values[3:7]),
            velocity_m_s=velocity_fit(times, positions),
            force_n=np.array(force),
            torque_nm=np.array(torque),
            angular_velocity_rad_s=angular_velocity_fit(times, orientations),
        )

    def wait_state(
        self, timeout_s: float, *, after_seq: int = 0, after_stamp_ns: int = 0, since_ns: int = 0
    ) -> RobotState | None:
        """The first state with a new pose (``None`` after ``timeout_s`` seconds).

        The pose must be newer than ``after_seq``, stamped at or after ``after_stamp_ns``,
        and a wrench must have come.

        Poses stamped before ``since_ns`` are left out of the velocity (a reset).
        """
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                if (
                    self._pose_seq > after_seq
                    and self._wrench_at > 0.0
                    and self._poses[-1][0] >= after_stamp_ns
                ):
                    return self._snapshot(max(since_ns, after_stamp_ns))
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    return None
                self._cond.wait(remaining)

    def stale(self, stale_s: float) -> bool:
        """Whether no wrench or no pose arrived within the last ``stale_s`` seconds."""
        now = time.monotonic()
        with self._cond:
            return now - self._pose_at > stale_s or now - self._wrench_at > stale_s


__all__ = ["RobotState", "StateListener", "angular_velocity_fit", "velocity_fit"]
