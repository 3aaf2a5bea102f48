"""The 6-D control core: a Cartesian impedance with a pose set-point, and its stop rules.

The law and the rules in words: docs/algorithm.md#6-d-reproduction.

The translational half is the version-1 law (:mod:`services.executor.control`) of the
record's translation; this module adds the rotation. Everything is about the record's
reference point (the centre of compliance): its position, the tool's orientation, the
point's twist and the wrench about it (:func:`at_reference_point` moves a tool-frame
state there). Base frame; metres, radians, newtons, seconds.

- **Gains** ``K``, ``D``: 6x6 (:mod:`services.executor.gains6d`).
- **Law** ``w = K (x* - x, log(q* q^-1)) - D (v, omega)``
  (:func:`services.robotbus.pose_law.command_wrench`): the rotational spring acts on the
  rotation vector of the orientation error, on SO(3), along the shortest path.
- **Set-point**: the position moves ``d v dt`` along the direction (``speed_m_s``), the
  orientation turns ``omega* dt`` about the angular direction (``speed_rad_s``; with none
  it is held at the start): ``q*_t = exp(d_r speed_rad_s dt) q*_{t-1}``. Each waits on its
  own: a position step whose spring force would pass ``setpoint_force_cap_share *
  force_limit`` (or leave the workspace) is not taken, nor a turn whose spring torque
  ``|K_r log(q* q^-1)|`` would pass ``setpoint_torque_cap_share * torque_limit``.
- **Limits**: ``force_limit = min(force_limit_n, max_force_n)``, ``torque_limit =
  min(rotation.execution.torque_limit_nm, max_torque_nm)``.
- **Stop rules**, every period in this order: the measured force above its limit
  (``force_limit``); the measured torque about the reference point above its limit
  (``torque_limit``); outside the workspace; ``time_limit_s``; the translational travel
  rule (:mod:`services.executor.travel`, ``travel``); turned past the learned angle,
  ``travel_rad * (1 + travel_margin)`` of net rotation from the start orientation, with an
  angular direction (``turn``); the stall: slow in translation (the travel rule's sense)
  *and* in rotation (an angular speed below ``speed_rad_s * stall_speed_m_s / speed_m_s``,
  or ``hold_stall_rad_s`` for a held orientation) for ``stall_time_s`` (``stall``): a peg
  that stopped sinking but still turns upright is not stalled.

:meth:`ImpedanceController6D.update` is the in-process loop (a fixed period; the wrench
computed here); :meth:`ImpedanceController6D.advance` is remote control (the robot applies
the law of ``ImpedanceCommandV2``; the executor moves the set-point by the stamps' ``dt``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray, Vec3
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.executor.gains6d import Gains6, impedance_gains_6d
from cprim.services.executor.options import ControllerOptions, RotationOptions, StopReason
from cprim.services.executor.travel import TravelRule
from cprim.services.robotbus import pose_law
from cprim.services.robotbus.messages import CommandMode, ImpedanceCommandV2


class PoseState(NamedTuple):
    """The state of the reference point, base frame.

    Attributes
    ----------
    position_m, orientation_xyzw
        Shape (3,) and (4,): the point's position and the tool's orientation.
    velocity_m_s, angular_velocity_rad_s
        Shape (3,) each: the point's velocity and the tool's angular velocity.
    force_n, torque_nm
        Shape (3,) each: the measured contact wrench on the tool, the torque about the point.
    """

    position_m: FloatArray
    orientation_xyzw: FloatArray
    velocity_m_s: FloatArray
    angular_velocity_rad_s: FloatArray
    force_n: FloatArray
    torque_nm: FloatArray


def _vec3(values: npt.ArrayLike) -> FloatArray:
    return np.asarray(values, dtype=np.float64).reshape(3)


def _plain(vector: FloatArray) -> Vec3:
    return (float(vector[0]), float(vector[1]), float(vector[2]))


def at_reference_point(tool: PoseState, reference_point_m: npt.ArrayLike) -> PoseState:
    """A state of the tool frame's origin (torque about it) moved to the reference point.

    With ``r = R(q) p_ref`` (the point from the tool frame's origin, base frame): the
    position ``x + r``, velocity ``v + omega x r``, torque ``tau - r x F``; the orientation,
    the angular velocity and the force are the same.

    Parameters
    ----------
    tool
        The tool frame's state, base frame.
    reference_point_m
        Shape (3,): the reference point in the tool frame, metres.
    """
    q = pose_law.unit_quaternion(tool.orientation_xyzw, "orientation_xyzw")
    omega = _vec3(tool.angular_velocity_rad_s)
    force = _vec3(tool.force_n)
    r = pose_law.rotate(q, _vec3(reference_point_m))
    return PoseState(
        _vec3(tool.position_m) + r,
        q,
        _vec3(tool.velocity_m_s) + pose_law.cross(omega, r),
        omega,
        force,
        _vec3(tool.torque_nm) - pose_law.cross(r, force),
    )


class ImpedanceController6D:
    """The 6-D impedance law and stop rules of one version-2 primitive (module docstring).

    Call :meth:`start` with the first state, then :meth:`update` (or :meth:`advance`) each
    period; :attr:`stop_reason` is set when a rule fires.

    Parameters
    ----------
    record
        A version-2 record with a rotational part.
    mass_kg
        Mass the translational damping is computed for.
    period_s
        Control period of :meth:`update`, seconds.
    options, rotation_options
        The executor's choices (caps, limits, workspace, stall of a held orientation).

    Raises
    ------
    ValueError
        If the record has no rotational part.
    """

    def __init__(
        self,
        record: PrimitiveRecordV2,
        *,
        mass_kg: float,
        period_s: float,
        options: ControllerOptions | None = None,
        rotation_options: RotationOptions | None = None,
    ) -> None:
        self.options = options or ControllerOptions()
        self.rotation_options = rotation_options or RotationOptions()
        self.gains: Gains6 = impedance_gains_6d(record, mass_kg, self.options)
        assert record.rotation is not None  # impedance_gains_6d refuses it
        self.execution = record.execution
        rotation = record.rotation.execution
        self.period_s = period_s
        self._k = self.gains.stiffness
        self._d = self.gains.damping
        self._k_t = self.gains.translational.stiffness_n_m
        self._k_r = self.gains.rotational_stiffness_nm_rad
        self._direction = np.asarray(record.direction, dtype=np.float64)
        angular = record.rotation.direction
        self._angular_direction = None if angular is None else np.asarray(angular, np.float64)
        self._speed_rad_s = rotation.speed_rad_s if angular is not None else 0.0
        point = record.rotation.reference_point_m
        self.reference_point_m = (float(point[0]), float(point[1]), float(point[2]))
        force_limit = self.execution.force_limit_n
        if self.options.max_force_n is not None:
            force_limit = min(force_limit, self.options.max_force_n)
        torque_limit = rotation.torque_limit_nm
        if self.rotation_options.max_torque_nm is not None:
            torque_limit = min(torque_limit, self.rotation_options.max_torque_nm)
        self.force_limit_n = force_limit
        self.torque_limit_nm = torque_limit
        self._force_cap = self.options.setpoint_force_cap_share * force_limit
        self._torque_cap = self.rotation_options.setpoint_torque_cap_share * torque_limit
        lo, hi = self.options.workspace
        self._lo, self._hi = np.asarray(lo), np.asarray(hi)
        self.travel = TravelRule(self.execution, record.direction)
        self.turn_limit_rad: float | None = None
        if angular is not None and rotation.travel_rad > 0.0:
            self.turn_limit_rad = rotation.travel_rad * (1.0 + self.execution.travel_margin)
        if self._speed_rad_s > 0.0:
            share = self.execution.stall_speed_m_s / self.execution.speed_m_s
            self.stall_rad_s = self._speed_rad_s * share
        else:
            self.stall_rad_s = self.rotation_options.hold_stall_rad_s
        self.stop_reason: StopReason | None = None
        self._position_sp = np.zeros(3)
        self._orientation_sp = np.array([0.0, 0.0, 0.0, 1.0])
        self._start_position = np.zeros(3)
        self._start_orientation = np.array([0.0, 0.0, 0.0, 1.0])
        self._t0 = self._last_time_s = 0.0
        self._slow_since: float | None = None
        self.peak_force_n = self.peak_torque_nm = 0.0
        self.held_periods = self.held_rotation_periods = 0

    @property
    def time_limit_s(self) -> float:
        """The motion's time limit (the record's ``time_limit_s``), seconds."""
        return self.execution.time_limit_s

    @property
    def setpoint(self) -> tuple[FloatArray, FloatArray]:
        """The set-point: position (3,) metres and orientation (4,) ``(x, y, z, w)``."""
        return self._position_sp.copy(), self._orientation_sp.copy()

    def start(
        self, time_s: float, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike
    ) -> None:
        """Begin at the reference point's current pose: ``x*_0 = x_0``, ``q*_0 = q_0``."""
        self._position_sp = _vec3(position_m).copy()
        self._orientation_sp = pose_law.unit_quaternion(orientation_xyzw, "orientation_xyzw")
        self._start_position = self._position_sp.copy()
        self._start_orientation = self._orientation_sp.copy()
        self._t0 = self._last_time_s = time_s
        self._slow_since = None
        self.stop_reason = None
        self.peak_force_n = self.peak_torque_nm = 0.0
        self.held_periods = self.held_rotation_periods = 0

    def command(
        self, stamp_ns: int, frame_id: str, execution_id: str = "", *, hold: bool = False
    ) -> ImpedanceCommandV2:
        """The ``ImpedanceCommandV2`` of the current set-point and gains (HOLD if ``hold``)."""
        position, orientation = self.setpoint
        return ImpedanceCommandV2(
            stamp_ns=stamp_ns,
            frame_id=frame_id,
            mode=CommandMode.HOLD if hold else CommandMode.IMPEDANCE,
            setpoint_m=_plain(position),
            setpoint_xyzw=(
                float(orientation[0]),
                float(orientation[1]),
                float(orientation[2]),
                float(orientation[3]),
            ),
            reference_point_m=self.reference_point_m,
            stiffness=tuple(float(v) for v in self._k.reshape(36)),
            damping=tuple(float(v) for v in self._d.reshape(36)),
            execution_id=execution_id,
        )

    def stop(self, reason: StopReason) -> None:
        """End the motion from outside the law (stale state, an interruption)."""
        if self.stop_reason is None:
            self.stop_reason = reason

    def wrench(self, state: PoseState) -> FloatArray:
        """The law at the current set-point: ``(F, tau)``, shape (6,), N and N m."""
        error = pose_law.pose_error(
            self._position_sp, self._orientation_sp, state.position_m, state.orientation_xyzw
        )
        twist = np.concatenate([state.velocity_m_s, state.angular_velocity_rad_s])
        return pose_law.command_wrench(self._k, self._d, error, twist)

    def update(self, time_s: float, state: PoseState) -> FloatArray:
        """One control period: the stop rules, the set-point's step, the wrench to command.

        Returns
        -------
        numpy.ndarray
            Shape (6,): force (N) and torque about the reference point (N m), base frame;
            zero once stopped.
        """
        self._peaks(state)
        if self.stop_reason is None:
            self.stop_reason = self._stop_rule(time_s, state)
        if self.stop_reason is not None:
            return np.zeros(6)
        self._step(self.period_s, state)
        return self.wrench(state)

    def advance(self, time_s: float, state: PoseState) -> tuple[FloatArray, FloatArray] | None:
        """Remote control: the stop rules, then the set-point moved on by the stamps' ``dt``.

        A stamp not after the previous one moves nothing; a jump of more than
        ``options.stale_s`` stops the motion as stale.

        Returns
        -------
        tuple or None
            The pose set-point to command (:attr:`setpoint`); ``None`` once stopped.
        """
        if self.stop_reason is not None:
            return None
        self._peaks(state)
        dt = time_s - self._last_time_s
        if dt > self.options.stale_s:
            self.stop_reason = StopReason.STALE_STATE
            return None
        if dt <= 0.0:
            return self.setpoint
        reason = self._stop_rule(time_s, state)
        if reason is not None:
            self.stop_reason = reason
            return None
        self._last_time_s = time_s
        self._step(dt, state)
        return self.setpoint

    def _peaks(self, state: PoseState) -> None:
        self.peak_force_n = max(self.peak_force_n, float(np.linalg.norm(state.force_n)))
        self.peak_torque_nm = max(self.peak_torque_nm, float(np.linalg.norm(state.torque_nm)))

    def _step(self, dt: float, state: PoseState) -> None:
        candidate = self._position_sp + self._direction * (self.execution.speed_m_s * dt)
        spring = self._k_t @ (candidate - state.position_m)
        inside = bool(np.all(candidate >= self._lo) and np.all(candidate <= self._hi))
        if float(np.linalg.norm(spring)) <= self._force_cap and inside:
            self._position_sp = candidate
        else:
            self.held_periods += 1
        if self._angular_direction is None or self._speed_rad_s == 0.0:
            return
        turn = pose_law.exp(self._angular_direction * (self._speed_rad_s * dt))
        turned = pose_law.multiply(turn, self._orientation_sp)
        spring_torque = self._k_r @ pose_law.orientation_error(turned, state.orientation_xyzw)
        if float(np.linalg.norm(spring_torque)) <= self._torque_cap:
            self._orientation_sp = turned / np.linalg.norm(turned)
        else:
            self.held_rotation_periods += 1

    def _stop_rule(self, time_s: float, state: PoseState) -> StopReason | None:
        return self._limit_rule(time_s, state) or self._motion_rule(time_s, state)

    def _limit_rule(self, time_s: float, state: PoseState) -> StopReason | None:
        if float(state.force_n @ state.force_n) > self.force_limit_n**2:
            return StopReason.FORCE_LIMIT
        if float(state.torque_nm @ state.torque_nm) > self.torque_limit_nm**2:
            return StopReason.TORQUE_LIMIT
        position = state.position_m
        if not (np.all(position >= self._lo) and np.all(position <= self._hi)):
            return StopReason.WORKSPACE
        if time_s - self._t0 >= self.execution.time_limit_s:
            return StopReason.TIME_LIMIT
        return None

    def _motion_rule(self, time_s: float, state: PoseState) -> StopReason | None:
        position = state.position_m
        ends, slow = self.travel.check(
            _plain(self._start_position), _plain(position), _plain(state.velocity_m_s)
        )
        if ends:
            return StopReason.TRAVEL
        if self.turn_limit_rad is not None:
            turned = pose_law.angle_between(self._start_orientation, state.orientation_xyzw)
            if turned >= self.turn_limit_rad:
                return StopReason.TURN
        spin = float(np.linalg.norm(state.angular_velocity_rad_s))
        if not (slow and spin < self.stall_rad_s):
            self._slow_since = None
        elif self._slow_since is None:
            self._slow_since = time_s
        elif time_s - self._slow_since >= self.execution.stall_time_s:
            return StopReason.STALL
        return None


__all__ = ["ImpedanceController6D", "PoseState", "at_reference_point"]
