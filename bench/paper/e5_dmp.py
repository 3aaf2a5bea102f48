"""The DMP baseline of E5: a Cartesian DMP (position and orientation) of one demonstration,
tracked by a stiff 6-D impedance about the peg's tip.

:class:`PoseDmp` imitates one demonstration, referred to the record's reference point (the
tip), with ``movement_primitives.dmp.CartesianDMP`` (``execution_time`` = the
demonstration's duration, ``dt`` 0.01 s, 20 weights per dimension); for a new start it is
configured with the tip's start pose and the goal pose it learned (the demonstration's
last) and rolled out open loop: the translation *and* the orientation are replayed.

:class:`PoseTracker` follows that path, a
:class:`services.executor.backend6d.Controller6D` run by the same ``execute_6d`` loop as
the primitive: ``w = clip(K_t e_x, cap_f) + D_t (v_ref - v)`` and ``clip(K_r e_r, cap_t) +
D_r (omega_ref - omega)`` with the record's stiff values on every axis (500 N/m and
10 N m/rad, no compliant axis), the record's damping, the set-point caps of the executor
(half of each limit); stop rules: force and torque limits, the time limit (at least the
path's duration + 2 s), and once the path has ended the stall (slow in translation and in
rotation for ``stall_time_s``). As E4's DMP (:mod:`bench.paper.dmp`), in 6-D.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from movement_primitives.dmp import CartesianDMP  # type: ignore[import-untyped]

from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.executor.control6d import PoseState
from cprim.services.executor.options import ControllerOptions, RotationOptions, StopReason
from cprim.services.robotbus import pose_law

DMP_DT_S = 0.01
N_WEIGHTS = 20
DAMPING_RATIO = 0.7


def _wxyz(xyzw: FloatArray) -> FloatArray:
    return np.concatenate([xyzw[..., 3:4], xyzw[..., 0:3]], axis=-1)


def _xyzw(wxyz: FloatArray) -> FloatArray:
    return np.concatenate([wxyz[..., 1:4], wxyz[..., 0:1]], axis=-1)


def _capped(vector: FloatArray, cap: float) -> tuple[FloatArray, bool]:
    size = float(np.linalg.norm(vector))
    if size <= cap:
        return vector, False
    scaled: FloatArray = vector * (cap / size)
    return scaled, True


@dataclass
class PoseDmp:
    """A Cartesian DMP imitating one demonstration's pose (module docstring)."""

    dmp: CartesianDMP
    goal: FloatArray  # (7,): position, quaternion w, x, y, z
    execution_time_s: float

    @classmethod
    def learn(cls, demonstration: Demonstration) -> PoseDmp:
        """Imitate the positions and orientations of ``demonstration`` (referred already)."""
        if demonstration.orientation_xyzw is None:
            raise ValueError("the DMP baseline needs a demonstration with orientations")
        t_s = (demonstration.pose_t_ns - demonstration.pose_t_ns[0]) * 1e-9
        quats = _wxyz(np.asarray(demonstration.orientation_xyzw, dtype=np.float64))
        # One hemisphere: q and -q are the same orientation, the DMP's log map is not.
        signs = np.where(np.cumprod(np.sign(np.sum(quats[1:] * quats[:-1], axis=1))) < 0, -1, 1)
        quats[1:] *= signs[:, None]
        y = np.hstack([np.asarray(demonstration.position_m, dtype=np.float64), quats])
        duration = float(t_s[-1])
        dmp = CartesianDMP(execution_time=duration, dt=DMP_DT_S, n_weights_per_dim=N_WEIGHTS)
        dmp.imitate(t_s, y)
        return cls(dmp, y[-1].copy(), duration)

    def reference(
        self, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The open-loop path from a start pose: times (T,), positions (T, 3), xyzw (T, 4)."""
        q = np.asarray(orientation_xyzw, dtype=np.float64)
        start_wxyz = _wxyz(q)
        if float(start_wxyz @ self.goal[3:]) < 0.0:
            start_wxyz = -start_wxyz
        start = np.concatenate([np.asarray(position_m, dtype=np.float64), start_wxyz])
        self.dmp.configure(start_y=start, goal_y=self.goal)
        times, path = self.dmp.open_loop()
        path = np.asarray(path, dtype=np.float64)
        quats = _xyzw(path[:, 3:7])
        quats /= np.linalg.norm(quats, axis=1, keepdims=True)
        return np.asarray(times, dtype=np.float64), path[:, 0:3], quats


class PoseTracker:
    """Tracks a pose path about the reference point with a stiff 6-D impedance.

    Parameters
    ----------
    times_s, positions_m, orientations_xyzw
        The path (T,), (T, 3), (T, 4) of the reference point, from 0 s.
    record
        The 6-D primitive: its limits, stall rule, time limit, stiff gains, reference point.
    mass_kg, period_s
        The tool's mass (translational damping) and the control period.
    """

    def __init__(
        self,
        times_s: FloatArray,
        positions_m: FloatArray,
        orientations_xyzw: FloatArray,
        *,
        record: PrimitiveRecordV2,
        mass_kg: float,
        period_s: float,
        options: ControllerOptions | None = None,
        rotation_options: RotationOptions | None = None,
    ) -> None:
        assert record.rotation is not None
        options = options or ControllerOptions()
        rotation_options = rotation_options or RotationOptions()
        execution, rotation = record.execution, record.rotation.execution
        self._times = times_s
        self._positions = positions_m
        self._quats = orientations_xyzw
        self._speeds = np.gradient(positions_m, times_s, axis=0)
        steps = [
            pose_law.orientation_error(b, a) / max(tb - ta, 1e-9)
            for a, b, ta, tb in zip(
                orientations_xyzw[:-1],
                orientations_xyzw[1:],
                times_s[:-1],
                times_s[1:],
                strict=True,
            )
        ]
        self._spins = np.vstack([*steps, np.zeros(3)]) if steps else np.zeros((1, 3))
        self._end_s = float(times_s[-1])
        self._k_t = execution.stiffness_n_m
        self._d_t = 2.0 * execution.damping_ratio * math.sqrt(execution.stiffness_n_m * mass_kg)
        self._k_r = rotation.stiffness_nm_rad
        self._d_r = rotation.damping_nms_rad
        self._force_limit = execution.force_limit_n
        self._torque_limit = rotation.torque_limit_nm
        self._force_cap = options.setpoint_force_cap_share * execution.force_limit_n
        self._torque_cap = rotation_options.setpoint_torque_cap_share * rotation.torque_limit_nm
        self._stall_m_s = execution.stall_speed_m_s
        self._stall_rad_s = rotation_options.hold_stall_rad_s
        self._stall_time = execution.stall_time_s
        self._time_limit = max(execution.time_limit_s, self._end_s + execution.stall_time_s + 1.0)
        point = record.rotation.reference_point_m
        self.reference_point_m = (float(point[0]), float(point[1]), float(point[2]))
        self._period = period_s
        self._t0 = 0.0
        self._slow_since: float | None = None
        self.stop_reason: StopReason | None = None
        self.peak_force_n = self.peak_torque_nm = 0.0
        self.held_periods = 0

    @property
    def time_limit_s(self) -> float:
        return self._time_limit

    def start(
        self,
        time_s: float,
        position_m: npt.ArrayLike,  # noqa: ARG002 - the path starts there
        orientation_xyzw: npt.ArrayLike,  # noqa: ARG002
    ) -> None:
        self._t0 = time_s
        self._slow_since = None
        self.stop_reason = None
        self.peak_force_n = self.peak_torque_nm = 0.0
        self.held_periods = 0

    def _stop_rule(self, elapsed: float, state: PoseState) -> StopReason | None:
        if float(np.linalg.norm(state.force_n)) > self._force_limit:
            return StopReason.FORCE_LIMIT
        if float(np.linalg.norm(state.torque_nm)) > self._torque_limit:
            return StopReason.TORQUE_LIMIT
        if elapsed >= self._time_limit:
            return StopReason.TIME_LIMIT
        if elapsed <= self._end_s:
            return None
        slow = float(np.linalg.norm(state.velocity_m_s)) < self._stall_m_s
        still = float(np.linalg.norm(state.angular_velocity_rad_s)) < self._stall_rad_s
        if not (slow and still):
            self._slow_since = None
        elif self._slow_since is None:
            self._slow_since = elapsed
        elif elapsed - self._slow_since >= self._stall_time:
            return StopReason.STALL
        return None

    def update(self, time_s: float, state: PoseState) -> FloatArray:
        """The wrench at the reference point for one period (zero once stopped)."""
        self.peak_force_n = max(self.peak_force_n, float(np.linalg.norm(state.force_n)))
        self.peak_torque_nm = max(self.peak_torque_nm, float(np.linalg.norm(state.torque_nm)))
        elapsed = time_s - self._t0
        if self.stop_reason is None:
            self.stop_reason = self._stop_rule(elapsed, state)
        if self.stop_reason is not None:
            return np.zeros(6)
        index = min(int(np.searchsorted(self._times, elapsed)), len(self._times) - 1)
        spring = self._k_t * (self._positions[index] - state.position_m)
        turn = self._k_r * pose_law.orientation_error(self._quats[index], state.orientation_xyzw)
        spring, held_f = _capped(spring, self._force_cap)
        turn, held_t = _capped(turn, self._torque_cap)
        self.held_periods += held_f or held_t
        wrench = np.empty(6)
        wrench[:3] = spring + self._d_t * (self._speeds[index] - state.velocity_m_s)
        wrench[3:] = turn + self._d_r * (self._spins[index] - state.angular_velocity_rad_s)
        return wrench


__all__ = ["PoseDmp", "PoseTracker"]
