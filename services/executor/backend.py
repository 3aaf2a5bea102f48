"""The executor's backend interfaces and the loop that runs a controller on a backend.

A :class:`Backend` is whatever moves the tool in-process: it reads the state (time,
position, velocity, measured contact force, all base frame), takes a force command, and
advances one control period. :func:`execute` runs a :class:`Controller` (the
:class:`~services.executor.control.ImpedanceController`) on it until a stop rule fires. A
:class:`CellBackend` can also put the tool at rest anywhere on its workpiece and knows the
goal: :func:`services.executor.run.run_local` runs a record on one from many starts.

These are protocols: a backend implements them without importing the executor. The MuJoCo
robot cell does (:class:`services.sim.backend.MujocoBackend`); nothing here imports a
simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray, Vec3
from cprim.services.executor.control import StopReason


class BackendState(Protocol):
    """The measured state of the tool, base frame.

    The arrays may be views into the backend's buffers that change at the next
    :meth:`Backend.step`; copy them to keep a value.

    Attributes
    ----------
    time_s
        Time of the measurement, seconds.
    position_m, velocity_m_s
        Shape (3,): tool position (m) and velocity (m/s).
    force_n
        Shape (3,): measured force of the environment on the tool, newtons.
    """

    time_s: float
    position_m: FloatArray
    velocity_m_s: FloatArray
    force_n: FloatArray


class Backend(Protocol):
    """What the executor needs from a robot: read state, command a force, step."""

    @property
    def mass_kg(self) -> float:
        """Mass the controller's damping is computed for, kilograms."""
        ...

    @property
    def period_s(self) -> float:
        """Control period: the time one :meth:`step` advances, seconds."""
        ...

    def read_state(self) -> BackendState:
        """The tool's current state."""
        ...

    def command(self, force_n: Vec3) -> None:
        """Set the force on the tool for the next period, newtons, base frame."""
        ...

    def step(self) -> None:
        """Advance one control period."""
        ...


class CellBackend(Backend, Protocol):
    """A backend that places the tool and knows the goal: a simulated robot cell."""

    @property
    def frame_id(self) -> str:
        """The base frame the state and the record's vectors are in."""
        ...

    @property
    def scene(self) -> str:
        """The name of the workpiece (scene)."""
        ...

    @property
    def has_goal(self) -> bool:
        """Whether the workpiece has a goal (a funnel's bottom, a groove's line)."""
        ...

    def starts_m(self, starts_m: npt.ArrayLike | None, *, count: int, seed: int) -> FloatArray:
        """The checked tool centres ``starts_m``, or ``count`` random ones drawn with ``seed``.

        Raises
        ------
        StartOffSurfaceError
            If a given start is not on the workpiece.
        """
        ...

    def reset(self, start_m: npt.ArrayLike) -> None:
        """Put the tool at rest at ``start_m`` (its centre), with no force applied."""
        ...

    def check(self) -> None:
        """Raise a :class:`~services.errors.ServiceError` if the last run was not valid.

        Raises
        ------
        SimulationError
            If the physics diverged.
        """
        ...

    def distance_to_goal_m(self, position_m: npt.ArrayLike) -> float:
        """Distance of a tool centre to the goal, metres (``nan`` without a goal)."""
        ...


class Controller(Protocol):
    """A control law :func:`execute` can run.

    :class:`~services.executor.control.ImpedanceController` is one; any other law with the
    same calls (e.g. a trajectory-tracking baseline) runs in the same loop.
    """

    stop_reason: StopReason | None
    peak_force_n: float
    held_periods: int

    @property
    def time_limit_s(self) -> float:
        """The motion's time limit, seconds (bounds the loop)."""
        ...

    def start(self, time_s: float, position_m: FloatArray) -> None:
        """Begin at the tool's current state."""
        ...

    def update(
        self, time_s: float, position_m: FloatArray, velocity_m_s: FloatArray, force_n: FloatArray
    ) -> Vec3:
        """The force for one control period; sets ``stop_reason`` to stop."""
        ...


@dataclass(frozen=True)
class Trace:
    """The motion sampled every ``trace_period_s`` (for figures and checks).

    Attributes
    ----------
    time_s
        Shape (K,): seconds since the start.
    position_m, force_n, command_n
        Shape (K, 3): tool position, measured contact force, commanded force.
    """

    time_s: FloatArray
    position_m: FloatArray
    force_n: FloatArray
    command_n: FloatArray


@dataclass(frozen=True)
class Execution:
    """How one run of a primitive went.

    Attributes
    ----------
    stop_reason
        The stop rule that ended it.
    start_m, final_m
        Shape (3,): tool position at the start and at the stop, metres.
    duration_s
        Time from the start to the stop, seconds.
    peak_force_n
        Largest measured contact force, newtons.
    periods
        Control periods run.
    held_periods
        Periods in which the set-point waited for the tool (its spring force at the cap).
    trace
        The sampled motion, if asked for.
    """

    stop_reason: StopReason
    start_m: FloatArray
    final_m: FloatArray
    duration_s: float
    peak_force_n: float
    periods: int
    held_periods: int
    trace: Trace | None = None


def execute(
    backend: Backend, controller: Controller, *, trace_period_s: float | None = None
) -> Execution:
    """Run ``controller`` on ``backend`` from the tool's current state until it stops.

    The loop: read the state, ask the controller for a force, command it, step. When a stop
    rule fires a zero force is commanded and the loop ends. As a guard against a backend
    whose clock does not advance, the loop also ends after twice the time limit's periods
    (reported as a time-limit stop).

    Parameters
    ----------
    backend
        The robot.
    controller
        The control law, usually an
        :class:`~services.executor.control.ImpedanceController` (restarted at the current
        state).
    trace_period_s
        Sample the motion every this many seconds into :attr:`Execution.trace`; ``None``
        for no trace (the fastest loop).
    """
    state = backend.read_state()
    start = state.position_m.copy()
    t0 = state.time_s
    controller.start(t0, start)
    max_periods = 2 * math.ceil(controller.time_limit_s / backend.period_s) + 10
    trace_every = 0 if trace_period_s is None else max(1, round(trace_period_s / backend.period_s))
    rows: list[tuple[float, ...]] = []
    update, command, step, read = (
        controller.update,
        backend.command,
        backend.step,
        backend.read_state,
    )
    periods = 0
    while periods < max_periods:
        force = update(state.time_s, state.position_m, state.velocity_m_s, state.force_n)
        if trace_every and periods % trace_every == 0:
            rows.append((state.time_s - t0, *state.position_m, *state.force_n, *force))
        if controller.stop_reason is not None:
            break
        command(force)
        step()
        state = read()
        periods += 1
    command((0.0, 0.0, 0.0))
    reason = controller.stop_reason or StopReason.TIME_LIMIT
    trace = None
    if trace_every:
        table = np.array(rows, dtype=np.float64).reshape(-1, 10)
        trace = Trace(table[:, 0], table[:, 1:4], table[:, 4:7], table[:, 7:10])
    return Execution(
        stop_reason=reason,
        start_m=start,
        final_m=state.position_m.copy(),
        duration_s=state.time_s - t0,
        peak_force_n=controller.peak_force_n,
        periods=periods,
        held_periods=controller.held_periods,
        trace=trace,
    )
