"""The executor's 6-D backend interfaces and the loop that runs a 6-D controller on one.

The 6-D counterpart of :mod:`services.executor.backend`. A :class:`Backend6D` moves a tool
with orientation in-process: it reads the state of the **tool origin** (the F/T sensor's
origin: its position, the tool's orientation, their velocities, and the measured wrench of
the environment on the tool, the torque about the tool origin; base frame), takes a
wrench command (force, and torque about the tool origin), and advances one control period.
:func:`execute_6d` runs a :class:`Controller6D` (the
:class:`~services.executor.control6d.ImpedanceController6D`) on it, referring each state to
the record's reference point (:func:`~services.executor.control6d.at_reference_point`) and
the commanded torque back to the tool origin. A :class:`CellBackend6D` also places the tool
(position and orientation) and knows the goal, its distance and its angle error:
:func:`services.executor.run6d.run_local_6d` runs a version-2 record on one from many starts.

These are protocols: a backend implements them without importing the executor (the MuJoCo
peg cell does: :class:`services.sim.peg_backend.PegBackend`); nothing here imports a
simulator. Units: metres, radians, newtons, seconds; quaternions ``(x, y, z, w)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray
from cprim.services.executor.control6d import PoseState, at_reference_point
from cprim.services.executor.options import StopReason
from cprim.services.robotbus import pose_law

#: A pose of the tool origin: position (3,) metres and orientation (4,) ``(x, y, z, w)``.
Pose = tuple[FloatArray, FloatArray]


class Backend6DState(Protocol):
    """The measured state of the tool origin, base frame.

    The arrays may be views that change at the next :meth:`Backend6D.step`.

    Attributes
    ----------
    time_s
        Time of the measurement, seconds.
    position_m, orientation_xyzw
        Shape (3,) and (4,): the tool origin's position (m) and the tool's orientation.
    velocity_m_s, angular_velocity_rad_s
        Shape (3,) each: the tool origin's velocity (m/s), the angular velocity (rad/s).
    force_n, torque_nm
        Shape (3,) each: the wrench of the environment on the tool, the torque about the
        tool origin (N, N m).
    """

    time_s: float
    position_m: FloatArray
    orientation_xyzw: FloatArray
    velocity_m_s: FloatArray
    angular_velocity_rad_s: FloatArray
    force_n: FloatArray
    torque_nm: FloatArray


class Backend6D(Protocol):
    """What the 6-D executor needs from a robot: read state, command a wrench, step."""

    @property
    def mass_kg(self) -> float:
        """Mass the translational damping is computed for, kilograms."""
        ...

    @property
    def inertia_kg_m2(self) -> float:
        """The smallest rotational inertia the rotational gains act on, kg m^2 (checks)."""
        ...

    @property
    def period_s(self) -> float:
        """Control period: the time one :meth:`step` advances, seconds."""
        ...

    def read_state(self) -> Backend6DState:
        """The tool origin's current state."""
        ...

    def command(self, force_n: FloatArray, torque_nm: FloatArray) -> None:
        """Set the wrench for the next period: force (N), torque about the tool origin (N m)."""
        ...

    def step(self) -> None:
        """Advance one control period."""
        ...


class CellBackend6D(Backend6D, Protocol):
    """A 6-D backend that places the tool and knows the goal: a simulated cell."""

    @property
    def frame_id(self) -> str:
        """The base frame of the state and of the record's vectors."""
        ...

    @property
    def scene(self) -> str:
        """The name of the workpiece (scene)."""
        ...

    @property
    def has_goal(self) -> bool:
        """Whether the workpiece has a goal pose (a hole's bottom)."""
        ...

    def starts(self, poses: list[Pose] | None, *, count: int, seed: int) -> list[Pose]:
        """Tool-origin poses at rest on the work: ``poses`` placed there, or ``count`` drawn.

        Raises
        ------
        ServiceError
            A subclass, if a given pose cannot be placed on the work.
        """
        ...

    def reset(self, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike) -> None:
        """Put the tool origin at rest at that pose, with no wrench applied."""
        ...

    def check(self) -> None:
        """Raise a :class:`~services.errors.ServiceError` if the last run was not valid."""
        ...

    def distance_to_goal_m(
        self, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike
    ) -> float:
        """Distance of the tool at that pose to its goal position, metres (``nan``: none)."""
        ...

    def angle_to_goal_deg(self, orientation_xyzw: npt.ArrayLike) -> float:
        """Angle of the tool's orientation from the goal's, degrees (``nan``: none)."""
        ...


class Controller6D(Protocol):
    """A 6-D control law :func:`execute_6d` can run (its state is the reference point's).

    :class:`~services.executor.control6d.ImpedanceController6D` is one; a trajectory
    tracker with the same calls (a baseline) runs in the same loop.
    """

    stop_reason: StopReason | None
    peak_force_n: float
    peak_torque_nm: float
    held_periods: int

    @property
    def reference_point_m(self) -> tuple[float, float, float]:
        """The point the law is about, tool frame, metres."""
        ...

    @property
    def time_limit_s(self) -> float:
        """The motion's time limit, seconds (bounds the loop)."""
        ...

    def start(
        self, time_s: float, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike
    ) -> None:
        """Begin at the reference point's current pose."""
        ...

    def update(self, time_s: float, state: PoseState) -> FloatArray:
        """The wrench (6,) at the reference point for one period; sets ``stop_reason``."""
        ...


@dataclass(frozen=True)
class Trace6D:
    """The motion sampled every ``trace_period_s`` (tool origin; for figures and checks).

    Attributes
    ----------
    time_s
        Shape (K,): seconds since the start.
    position_m, orientation_xyzw
        Shape (K, 3) and (K, 4): the tool origin's pose.
    force_n, torque_nm
        Shape (K, 3) each: the measured wrench, the torque about the reference point.
    """

    time_s: FloatArray
    position_m: FloatArray
    orientation_xyzw: FloatArray
    force_n: FloatArray
    torque_nm: FloatArray


@dataclass(frozen=True)
class Execution6D:
    """How one 6-D run went (poses of the tool origin).

    Attributes
    ----------
    stop_reason
        The stop rule that ended it.
    start_m, final_m
        Shape (3,): the tool origin at the start and at the stop, metres.
    start_xyzw, final_xyzw
        Shape (4,): the orientation at the start and at the stop.
    duration_s
        Time from the start to the stop, seconds.
    peak_force_n, peak_torque_nm
        Largest measured force, and torque about the reference point.
    periods, held_periods
        Control periods run, and those in which the position set-point waited at its cap.
    trace
        The sampled motion, if asked for.
    """

    stop_reason: StopReason
    start_m: FloatArray
    final_m: FloatArray
    start_xyzw: FloatArray
    final_xyzw: FloatArray
    duration_s: float
    peak_force_n: float
    peak_torque_nm: float
    periods: int
    held_periods: int
    trace: Trace6D | None = None


def _tool_state(state: Backend6DState) -> PoseState:
    return PoseState(
        state.position_m,
        state.orientation_xyzw,
        state.velocity_m_s,
        state.angular_velocity_rad_s,
        state.force_n,
        state.torque_nm,
    )


def execute_6d(
    backend: Backend6D, controller: Controller6D, *, trace_period_s: float | None = None
) -> Execution6D:
    """Run ``controller`` on ``backend`` from the tool's current state until it stops.

    Every period: read the tool origin's state, refer it to the controller's reference
    point (``x + r``, ``v + omega x r``, ``tau - r x F`` with ``r = R(q) p_ref``), ask for
    the wrench ``(F, tau_p)`` there, command ``F`` and the torque about the tool origin
    ``tau_p + r x F``, step. When a stop rule fires a zero wrench is commanded and the loop
    ends; as a guard against a clock that does not advance, also after twice the time
    limit's periods (a time-limit stop).
    """
    point = np.asarray(controller.reference_point_m, dtype=np.float64)
    state = backend.read_state()
    start_m = np.array(state.position_m, dtype=np.float64)
    start_xyzw = np.array(state.orientation_xyzw, dtype=np.float64)
    at_point = at_reference_point(_tool_state(state), point)
    t0 = state.time_s
    controller.start(t0, at_point.position_m, at_point.orientation_xyzw)
    max_periods = 2 * math.ceil(controller.time_limit_s / backend.period_s) + 10
    trace_every = 0 if trace_period_s is None else max(1, round(trace_period_s / backend.period_s))
    rows: list[FloatArray] = []
    periods = 0
    while periods < max_periods:
        wrench = controller.update(state.time_s, at_point)
        if trace_every and periods % trace_every == 0:
            rows.append(
                np.concatenate(
                    [
                        [state.time_s - t0],
                        state.position_m,
                        state.orientation_xyzw,
                        at_point.force_n,
                        at_point.torque_nm,
                    ]
                )
            )
        if controller.stop_reason is not None:
            break
        lever = pose_law.rotate(at_point.orientation_xyzw, point)
        force = wrench[:3]
        backend.command(force, wrench[3:] + pose_law.cross(lever, force))
        backend.step()
        state = backend.read_state()
        at_point = at_reference_point(_tool_state(state), point)
        periods += 1
    backend.command(np.zeros(3), np.zeros(3))
    trace = None
    if trace_every:
        table = np.array(rows, dtype=np.float64).reshape(-1, 14)
        trace = Trace6D(table[:, 0], table[:, 1:4], table[:, 4:8], table[:, 8:11], table[:, 11:14])
    return Execution6D(
        stop_reason=controller.stop_reason or StopReason.TIME_LIMIT,
        start_m=start_m,
        final_m=np.array(state.position_m, dtype=np.float64),
        start_xyzw=start_xyzw,
        final_xyzw=np.array(state.orientation_xyzw, dtype=np.float64),
        duration_s=state.time_s - t0,
        peak_force_n=controller.peak_force_n,
        peak_torque_nm=controller.peak_torque_nm,
        periods=periods,
        held_periods=controller.held_periods,
        trace=trace,
    )


__all__ = [
    "Backend6D",
    "Backend6DState",
    "CellBackend6D",
    "Controller6D",
    "Execution6D",
    "Pose",
    "Trace6D",
    "execute_6d",
]
