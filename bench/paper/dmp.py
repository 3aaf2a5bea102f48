"""The DMP baseline of E4: a DMP learned on one demonstration, tracked by a stiff impedance.

:class:`DmpBaseline` imitates one demonstration with ``movement_primitives.dmp.DMP``
(3 dimensions, ``execution_time`` = the demonstration's duration, ``dt`` 0.01 s, 20 weights
per dimension); for a new start it is configured with ``start_y`` = the tool's start and
``goal_y`` = the goal it learned (the demonstration's last position) and rolled out open
loop. That path is the reference of :class:`DmpTracker`, a
:class:`services.executor.backend.Controller` that :func:`services.executor.backend.
execute` runs in the same MuJoCo loop as the compliant primitive:

- ``F = clip(K (x_ref - x), cap) + D (xdot_ref - xdot)`` with ``K`` = 500 N/m on every axis
  (the primitive's stiff value), ``D = 2 zeta sqrt(K m)`` with ``zeta`` = 0.7, and the
  spring force clipped at the primitive's set-point cap
  (``setpoint_force_cap_share * force_limit_n``); a clipped period counts as *held*;
- stop rules, in the executor's order: contact force above ``force_limit_n``, the time
  limit (the primitive's, at least the path's duration + 2 s), and - once the reference has
  ended - a stall (slower than ``stall_speed_m_s`` for ``stall_time_s``). There is no
  travel rule: the DMP's path ends at its goal.

:func:`run_dmp` runs it from many starts on a scene and judges each run with
``services.executor.results.judge``, like the primitive's runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from movement_primitives.dmp import DMP  # type: ignore[import-untyped]

from cprim.schemas import Demonstration, ExecutionParams, PrimitiveRecord
from cprim.schemas.arrays import FloatArray, Vec3
from cprim.services.executor.backend import Trace, execute
from cprim.services.executor.control import ControllerOptions, StopReason
from cprim.services.executor.results import judge
from cprim.services.sim.backend import MujocoBackend
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.scene import Scene

#: Paper Sec. IV / docs/algorithm.md#reproduction: stiff axes and the damping ratio.
STIFFNESS_N_M = 500.0
DAMPING_RATIO = 0.7
N_WEIGHTS = 20
DMP_DT_S = 0.01


@dataclass
class DmpBaseline:
    """A DMP imitating one demonstration (see the module docstring)."""

    dmp: DMP
    learned_goal_m: FloatArray
    execution_time_s: float

    @classmethod
    def learn(cls, demonstration: Demonstration) -> DmpBaseline:
        t_s = (demonstration.pose_t_ns - demonstration.pose_t_ns[0]) * 1e-9
        duration = float(t_s[-1])
        dmp = DMP(n_dims=3, execution_time=duration, dt=DMP_DT_S, n_weights_per_dim=N_WEIGHTS)
        dmp.imitate(t_s, np.asarray(demonstration.position_m, dtype=np.float64))
        return cls(dmp, np.array(dmp.goal_y, dtype=np.float64), duration)

    def reference(self, start_m: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The open-loop path (times (T,), positions (T, 3)) from ``start_m`` to the goal."""
        self.dmp.configure(
            start_y=np.asarray(start_m, dtype=np.float64), goal_y=self.learned_goal_m
        )
        times, positions = self.dmp.open_loop()
        return np.asarray(times, dtype=np.float64), np.asarray(positions, dtype=np.float64)


class DmpTracker:
    """Tracks a reference path with a stiff impedance; a :class:`Controller` for ``execute``.

    Parameters
    ----------
    reference_t_s, reference_m
        Shapes (T,) and (T, 3): the path, from 0 s.
    execution
        The compliant primitive's execution parameters: the force limit and cap, the stall
        rule and the time limit are taken from it, so both controllers stop alike.
    mass_kg, period_s
        The tool's mass (for the damping) and the control period.
    options
        The executor options (the set-point cap share).
    """

    def __init__(
        self,
        reference_t_s: FloatArray,
        reference_m: FloatArray,
        *,
        execution: ExecutionParams,
        mass_kg: float,
        period_s: float,
        options: ControllerOptions | None = None,
    ) -> None:
        options = options or ControllerOptions()
        steps = max(1, math.ceil(float(reference_t_s[-1]) / period_s))
        grid = np.arange(steps + 1) * period_s
        path = np.stack([np.interp(grid, reference_t_s, reference_m[:, j]) for j in range(3)], 1)
        speed = np.gradient(path, period_s, axis=0)
        self._path = [tuple(row) for row in path.tolist()]
        self._speed = [tuple(row) for row in speed.tolist()]
        self._end_s = float(grid[-1])
        self._k = STIFFNESS_N_M
        self._d = 2.0 * DAMPING_RATIO * math.sqrt(STIFFNESS_N_M * mass_kg)
        self._cap = options.setpoint_force_cap_share * execution.force_limit_n
        self._force_limit2 = execution.force_limit_n**2
        self._stall2 = execution.stall_speed_m_s**2
        self._stall_time = execution.stall_time_s
        self._time_limit = max(execution.time_limit_s, self._end_s + execution.stall_time_s + 1.0)
        self._period = period_s
        self._t0 = 0.0
        self._slow_since: float | None = None
        self.stop_reason: StopReason | None = None
        self.peak_force_n = 0.0
        self.held_periods = 0

    @property
    def time_limit_s(self) -> float:
        return self._time_limit

    def start(self, time_s: float, position_m: FloatArray) -> None:  # noqa: ARG002
        self._t0 = time_s
        self._slow_since = None
        self.stop_reason = None
        self.peak_force_n = 0.0
        self.held_periods = 0

    def _stop_rule(self, elapsed: float, speed2: float, force2: float) -> StopReason | None:
        if force2 > self._force_limit2:
            return StopReason.FORCE_LIMIT
        if elapsed >= self._time_limit:
            return StopReason.TIME_LIMIT
        if elapsed <= self._end_s:
            return None
        if speed2 < self._stall2:
            if self._slow_since is None:
                self._slow_since = elapsed
            elif elapsed - self._slow_since >= self._stall_time:
                return StopReason.STALL
        else:
            self._slow_since = None
        return None

    def update(
        self, time_s: float, position_m: FloatArray, velocity_m_s: FloatArray, force_n: FloatArray
    ) -> Vec3:
        px, py, pz = position_m.tolist()
        vx, vy, vz = velocity_m_s.tolist()
        fx, fy, fz = force_n.tolist()
        force2 = fx * fx + fy * fy + fz * fz
        if force2 > self.peak_force_n * self.peak_force_n:
            self.peak_force_n = math.sqrt(force2)
        elapsed = time_s - self._t0
        reason = self._stop_rule(elapsed, vx * vx + vy * vy + vz * vz, force2)
        if reason is not None:
            self.stop_reason = reason
            return (0.0, 0.0, 0.0)
        index = min(round(elapsed / self._period), len(self._path) - 1)
        (rx, ry, rz), (ux, uy, uz) = self._path[index], self._speed[index]
        k, d = self._k, self._d
        sx, sy, sz = k * (rx - px), k * (ry - py), k * (rz - pz)
        spring = math.sqrt(sx * sx + sy * sy + sz * sz)
        if spring > self._cap:
            scale = self._cap / spring
            sx, sy, sz = sx * scale, sy * scale, sz * scale
            self.held_periods += 1
        return (sx + d * (ux - vx), sy + d * (uy - vy), sz + d * (uz - vz))


def run_dmp(
    scene: Scene,
    baseline: DmpBaseline,
    record: PrimitiveRecord,
    starts: FloatArray,
    *,
    trace_period_s: float | None = None,
    advance: Callable[[], None] | None = None,
) -> tuple[list[tuple[bool, float, float, float, str, FloatArray]], list[Trace]]:
    """Run the DMP baseline from every start on ``scene``."""
    cell = Cell(scene, CellParams())
    backend = MujocoBackend(cell)
    results, traces = [], []
    for start in starts:
        t_s, path = baseline.reference(start)
        tracker = DmpTracker(
            t_s,
            path,
            execution=record.execution,
            mass_kg=backend.mass_kg,
            period_s=backend.period_s,
        )
        backend.reset(start)
        run = execute(backend, tracker, trace_period_s=trace_period_s)
        backend.check()
        distance = backend.distance_to_goal_m(run.final_m)
        ok = judge(run.stop_reason, distance, backend.has_goal)
        results.append(
            (ok, distance, run.peak_force_n, run.duration_s, str(run.stop_reason), run.final_m)
        )
        if run.trace is not None:
            traces.append(run.trace)
        if advance is not None:
            advance()
    return results, traces
