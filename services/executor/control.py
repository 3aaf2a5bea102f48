"""The control core of the executor: the impedance law and its stop rules.

The law and the rules in words: docs/algorithm.md#reproduction.

Pure numpy and Python floats; no simulator. Given a primitive record and the tool's mass:

- **Stiffness** ``K = R V R^T``. ``R``'s columns are the compliant axes, then the remaining
  axes orthogonal to them and to the direction, then the direction (:func:`frame_basis`);
  ``V`` holds ``compliant_stiffness_n_m`` for compliant axes and ``stiffness_n_m`` for the
  others (paper eq. 7: 0 and 500 N/m).
- **Damping** ``D = R diag(d) R^T`` with ``d_i = 2 zeta sqrt(k_i m)`` on the stiff axes
  (``zeta = damping_ratio``, the paper's 0.7 read as the KUKA controller's dimensionless
  ratio). A compliant axis gets ``compliant_damping_share`` times the *stiff* axes'
  damping (1 by default: the same ``2 zeta sqrt(k_stiff m)``). A limp axis with none
  carries the tool's sideways momentum past the bottom: measured in the cell at a set-point
  speed of 8 cm/s, a tool coming down a funnel wall rides 4-5 mm up the opposite wall
  before friction settles it; with the default it arrives without overshoot. The damping
  adds no stiffness, so the geometry still decides where the tool ends.
- **Set-point** ``x*_t = x*_{t-1} + d v dt`` (eq. 7) from the start position, with
  ``v = speed_m_s``; it does not run away: a step that would make the spring force
  ``|K (x* - x)|`` exceed ``setpoint_force_cap_share * force_limit`` is not taken (the
  set-point waits for the tool), nor one that would leave the workspace.
- **Force** ``F = K (x* - x) - D xdot`` (eq. 6; gravity and the robot's dynamics are
  compensated by the backend).
- **Force limit** ``force_limit = min(force_limit_n, max_force_n)``: the record's, capped by
  the executor's own (:class:`ControllerOptions`).
- **Stop rules**, checked every control period in this order: the measured contact force
  above ``force_limit``; the tool outside the workspace (an axis-aligned box, base frame);
  ``time_limit_s`` elapsed; the travel rule (below); the tool slow for ``stall_time_s``
  (slower than ``stall_speed_m_s``; past the learned bound, no progress along the
  direction). Two more end a motion from outside the law: stale state (the robot's state
  did not come for ``stale_s``) and an interruption (:meth:`ImpedanceController.stop`).
- **Travel rule** (:mod:`services.executor.travel`): past the learned bound
  ``travel_m * (1 + travel_margin)`` of net displacement (the longest demonstration + 25 %)
  only guided progress goes on (along the direction and deflected by contact, each at the
  stall speed at least; a tool that makes no progress counts as slow for the stall rule),
  up to the hard cap ``travel_m * (1 + contact_travel_margin)``.

Two ways to run it. :meth:`ImpedanceController.update` is the in-process loop (the MuJoCo
backend): a fixed period, the force computed here. :meth:`ImpedanceController.advance` is
remote control (the Zenoh backend): the robot applies the law with the gains at its own
rate, and the executor only moves the set-point by ``speed * dt``, ``dt`` measured from the
state's stamps (so jitter in the arrival of the state does not change the set-point's speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.schemas import ExecutionParams, PrimitiveRecord
from cprim.schemas.arrays import FloatArray, Vec3
from cprim.services.executor.options import ControllerOptions, StopReason
from cprim.services.executor.travel import TravelRule


def frame_basis(direction: npt.ArrayLike, compliant_axes: npt.ArrayLike) -> FloatArray:
    """The rotation ``R`` whose columns are the compliant axes, the rest, and the direction.

    Parameters
    ----------
    direction
        Shape (3,): unit desired direction.
    compliant_axes
        Shape (n, 3), n in {0, 1, 2}: unit axes orthogonal to the direction.

    Returns
    -------
    numpy.ndarray
        Shape (3, 3), orthonormal; column 2 is the direction, columns ``0..n-1`` the
        compliant axes (the first one as given, the second one as ``direction x first``,
        which spans the same line as the record's), the others complete a right-handed
        frame.
    """
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    d = d / np.linalg.norm(d)
    axes = np.asarray(compliant_axes, dtype=np.float64).reshape(-1, 3)
    if len(axes) >= 1:
        first = axes[0] - (axes[0] @ d) * d
    else:
        first = np.cross(d, np.eye(3)[int(np.argmin(np.abs(d)))])
    first = first / np.linalg.norm(first)
    second = np.cross(d, first)  # spans the second compliant axis up to its sign
    basis: FloatArray = np.column_stack([first, second, d])
    return basis


@dataclass(frozen=True)
class Gains:
    """Stiffness and damping of the impedance law, base frame.

    Attributes
    ----------
    basis
        Shape (3, 3): ``R`` (see :func:`frame_basis`).
    stiffness_diag_n_m, damping_diag_n_s_m
        Shape (3,): ``V`` and the per-axis damping, along ``R``'s columns.
    """

    basis: FloatArray
    stiffness_diag_n_m: FloatArray
    damping_diag_n_s_m: FloatArray

    @property
    def stiffness_n_m(self) -> FloatArray:
        """``K = R V R^T``, shape (3, 3), N/m."""
        k: FloatArray = self.basis @ np.diag(self.stiffness_diag_n_m) @ self.basis.T
        return k

    @property
    def damping_n_s_m(self) -> FloatArray:
        """``D = R diag(d) R^T``, shape (3, 3), N s/m."""
        d: FloatArray = self.basis @ np.diag(self.damping_diag_n_s_m) @ self.basis.T
        return d


def impedance_gains(
    record: PrimitiveRecord, mass_kg: float, options: ControllerOptions | None = None
) -> Gains:
    """The stiffness and damping of ``record`` for a tool of ``mass_kg`` (module docstring)."""
    options = options or ControllerOptions()
    execution = record.execution
    n_axes = record.n_compliant_axes
    stiff = execution.stiffness_n_m
    stiffness = np.array(
        [execution.compliant_stiffness_n_m if i < n_axes else stiff for i in (0, 1, 2)]
    )
    stiff_damping = 2.0 * execution.damping_ratio * math.sqrt(stiff * mass_kg)
    damping = np.array(
        [
            options.compliant_damping_share * stiff_damping if i < n_axes else stiff_damping
            for i in (0, 1, 2)
        ]
    )
    return Gains(frame_basis(record.direction, record.compliant_axes), stiffness, damping)


def _flat(matrix: FloatArray) -> tuple[float, ...]:
    return tuple(float(v) for v in matrix.reshape(9))


class ImpedanceController:
    """The impedance law and stop rules of one primitive (see the module docstring).

    Call :meth:`start` with the tool's first state, then :meth:`update` once per control
    period with the measured state; it returns the force to command and sets
    :attr:`stop_reason` when a stop rule fires (the force is then zero).

    Parameters
    ----------
    record
        The primitive (validated by its schema).
    mass_kg
        Mass the damping is computed for (the tool's, or the robot's apparent mass).
    period_s
        Control period, seconds: the set-point advances ``speed_m_s * period_s`` per call.
    options
        Executor choices (set-point cap, compliant damping).
    """

    def __init__(
        self,
        record: PrimitiveRecord,
        *,
        mass_kg: float,
        period_s: float,
        options: ControllerOptions | None = None,
    ) -> None:
        self.options = options or ControllerOptions()
        self.execution: ExecutionParams = record.execution
        self.gains = impedance_gains(record, mass_kg, self.options)
        self.period_s = period_s
        execution = self.execution
        self._k = _flat(self.gains.stiffness_n_m)
        self._d = _flat(self.gains.damping_n_s_m)
        step = np.asarray(record.direction) * execution.speed_m_s * period_s
        self._step = (float(step[0]), float(step[1]), float(step[2]))
        k_step = self.gains.stiffness_n_m @ step
        self._k_step = (float(k_step[0]), float(k_step[1]), float(k_step[2]))
        limit = execution.force_limit_n
        if self.options.max_force_n is not None:
            limit = min(limit, self.options.max_force_n)
        self.force_limit_n = limit
        self._cap2 = (self.options.setpoint_force_cap_share * limit) ** 2
        self._force_limit2 = limit**2
        self._lo, self._hi = self.options.workspace
        self._direction = np.asarray(record.direction, dtype=np.float64)
        self._last_time_s = 0.0
        self.travel = TravelRule(execution, record.direction)
        self.stop_reason: StopReason | None = None
        self._setpoint: list[float] = [0.0, 0.0, 0.0]
        self._start: Vec3 = (0.0, 0.0, 0.0)
        self._t0 = 0.0
        self._slow_since: float | None = None
        self.peak_force_n = 0.0
        self.held_periods = 0

    @property
    def time_limit_s(self) -> float:
        """The record's time limit, seconds."""
        return self.execution.time_limit_s

    @property
    def travel_limit_m(self) -> float:
        """The learned bound, ``travel_m * (1 + travel_margin)``, metres."""
        return self.travel.bound_m

    @property
    def setpoint_m(self) -> FloatArray:
        """The current set-point ``x*``, shape (3,), metres."""
        return np.array(self._setpoint)

    def start(self, time_s: float, position_m: npt.ArrayLike) -> None:
        """Begin the motion at the tool's current position: ``x*_0 = x_0``."""
        x, y, z = (float(v) for v in np.asarray(position_m, dtype=np.float64).reshape(3))
        self._setpoint = [x, y, z]
        self._start = (x, y, z)
        self._t0 = time_s
        self._last_time_s = time_s
        self._slow_since = None
        self.stop_reason = None
        self.peak_force_n = 0.0
        self.held_periods = 0

    def update(
        self,
        time_s: float,
        position_m: FloatArray,
        velocity_m_s: FloatArray,
        force_n: FloatArray,
    ) -> Vec3:
        """One control period: check the stop rules, advance the set-point, return the force.

        Parameters
        ----------
        time_s
            Time of the measurement, seconds.
        position_m, velocity_m_s, force_n
            Shape (3,) each: tool position, velocity and the measured contact force (the
            environment's on the tool), base frame.

        Returns
        -------
        tuple of float
            The force to command, newtons, base frame; ``(0, 0, 0)`` once stopped.
        """
        px, py, pz = position_m.tolist()
        vx, vy, vz = velocity_m_s.tolist()
        fx, fy, fz = force_n.tolist()
        force2 = fx * fx + fy * fy + fz * fz
        if force2 > self.peak_force_n * self.peak_force_n:
            self.peak_force_n = math.sqrt(force2)
        reason = self._stop_rule(time_s, (px, py, pz), (vx, vy, vz), force2)
        if reason is not None:
            self.stop_reason = reason
            return (0.0, 0.0, 0.0)
        sp = self._setpoint
        lx, ly, lz = sp[0] - px, sp[1] - py, sp[2] - pz
        k = self._k
        sx = k[0] * lx + k[1] * ly + k[2] * lz
        sy = k[3] * lx + k[4] * ly + k[5] * lz
        sz = k[6] * lx + k[7] * ly + k[8] * lz
        ks = self._k_step
        cx, cy, cz = sx + ks[0], sy + ks[1], sz + ks[2]
        step = self._step
        nx, ny, nz = sp[0] + step[0], sp[1] + step[1], sp[2] + step[2]
        lo, hi = self._lo, self._hi
        if (
            cx * cx + cy * cy + cz * cz <= self._cap2
            and lo[0] <= nx <= hi[0]
            and lo[1] <= ny <= hi[1]
            and lo[2] <= nz <= hi[2]
        ):
            sp[0], sp[1], sp[2] = nx, ny, nz
            sx, sy, sz = cx, cy, cz
        else:
            self.held_periods += 1
        d = self._d
        return (
            sx - (d[0] * vx + d[1] * vy + d[2] * vz),
            sy - (d[3] * vx + d[4] * vy + d[5] * vz),
            sz - (d[6] * vx + d[7] * vy + d[8] * vz),
        )

    def _stop_rule(
        self, time_s: float, position: Vec3, velocity: Vec3, force2: float
    ) -> StopReason | None:
        if force2 > self._force_limit2:
            return StopReason.FORCE_LIMIT
        px, py, pz = position
        lo, hi = self._lo, self._hi
        if not (lo[0] <= px <= hi[0] and lo[1] <= py <= hi[1] and lo[2] <= pz <= hi[2]):
            return StopReason.WORKSPACE
        if time_s - self._t0 >= self.execution.time_limit_s:
            return StopReason.TIME_LIMIT
        ends, slow = self.travel.check(self._start, position, velocity)
        if ends:
            return StopReason.TRAVEL
        if not slow:
            self._slow_since = None
        elif self._slow_since is None:
            self._slow_since = time_s
        elif time_s - self._slow_since >= self.execution.stall_time_s:
            return StopReason.STALL
        return None

    def stop(self, reason: StopReason) -> None:
        """End the motion from outside the law (stale state, an interruption).

        Safe to call from a signal handler: it only sets :attr:`stop_reason` (if no rule
        fired yet); the loop running the controller sees it after the current period.
        """
        if self.stop_reason is None:
            self.stop_reason = reason

    def advance(
        self,
        time_s: float,
        position_m: npt.ArrayLike,
        velocity_m_s: npt.ArrayLike,
        force_n: npt.ArrayLike,
    ) -> FloatArray | None:
        """Remote control: check the stop rules and move the set-point on by ``speed * dt``.

        ``dt`` is the time since the previous call by the state's stamps. A stamp not after
        the previous one (a repeated or reordered sample) moves nothing; a jump of more than
        ``options.stale_s`` stops the motion as stale. The step is not taken (the set-point
        waits) if the spring force ``|K (x* - x)|`` at the new set-point would exceed
        ``setpoint_force_cap_share * force_limit``, or if it would leave the workspace.

        Parameters
        ----------
        time_s
            Stamp of the state, seconds (the robot's clock, same origin as :meth:`start`).
        position_m, velocity_m_s, force_n
            Shape (3,) each: tool position (m), velocity (m/s) and the measured contact force
            (N), base frame.

        Returns
        -------
        numpy.ndarray or None
            The set-point ``x*`` to command, shape (3,), metres, base frame; ``None`` once a
            stop rule fired (:attr:`stop_reason` says which).
        """
        if self.stop_reason is not None:
            return None
        position = np.asarray(position_m, dtype=np.float64).reshape(3)
        velocity = np.asarray(velocity_m_s, dtype=np.float64).reshape(3)
        force = np.asarray(force_n, dtype=np.float64).reshape(3)
        force2 = float(force @ force)
        self.peak_force_n = max(self.peak_force_n, math.sqrt(force2))
        dt = time_s - self._last_time_s
        if dt > self.options.stale_s:
            self.stop_reason = StopReason.STALE_STATE
            return None
        if dt <= 0.0:
            return self.setpoint_m
        x, y, z = (float(v) for v in position)
        vx, vy, vz = (float(v) for v in velocity)
        reason = self._stop_rule(time_s, (x, y, z), (vx, vy, vz), force2)
        if reason is not None:
            self.stop_reason = reason
            return None
        self._last_time_s = time_s
        candidate = np.array(self._setpoint) + self._direction * (self.execution.speed_m_s * dt)
        spring = self.gains.stiffness_n_m @ (candidate - position)
        lo, hi = np.asarray(self._lo), np.asarray(self._hi)
        inside = bool(np.all(candidate >= lo) and np.all(candidate <= hi))
        if float(spring @ spring) <= self._cap2 and inside:
            self._setpoint = [float(v) for v in candidate]
        else:
            self.held_periods += 1
        return self.setpoint_m


__all__ = [
    "ControllerOptions",
    "Gains",
    "ImpedanceController",
    "StopReason",
    "frame_basis",
    "impedance_gains",
]
