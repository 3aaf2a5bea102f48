"""The simulated robot's controller side: the executor's commands and the impedance law.

:class:`CommandInbox` receives ``cprim_msgs/msg/ImpedanceCommand`` payloads on Zenoh's
threads: it decodes and checks them there (nothing blocks but a short lock) and keeps the
latest accepted one in a lock-protected slot that the physics loop polls once per sample
period. A command is rejected, counted by kind and logged once per kind, when it does not
decode (``bad_payload``), is not in the robot's base frame (``wrong_frame``), has gains the
robot's 1 kHz controller cannot follow stably (``unstable_gains``: ``|K|_2 dt^2 / m > 1`` or
``|D|_2 dt / m > 1``, spectral norms), or arrives while the simulated teacher holds the
tool (``teaching``).

:class:`ImpedanceLaw` is what the robot's controller does with an IMPEDANCE command at
every physics step: ``F = K (x* - x) - D xdot`` (N, base frame), ``x`` and ``xdot`` the true
tool centre (m) and velocity (m/s) — the controller reads its own joints.

:class:`CommandAges` keeps the age of each IMPEDANCE command when the loop takes it up,
``robot now - command stamp`` on the robot's clock: the executor stamps a command with the
pose it answers, so this is the closed loop's delay pose -> executor -> command -> robot.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from enum import StrEnum

import numpy as np

from cprim.services.robotbus.errors import BadMessageError
from cprim.services.robotbus.messages import CommandMode, ImpedanceCommand, deserialize_command
from cprim.services.sim.cell import Cell

logger = logging.getLogger("cprim.sim.robot")


class RobotMode(StrEnum):
    """What the simulated robot is doing (the ``mode`` of its status)."""

    IDLE = "idle"
    """No command (none yet, or since a reset): no force."""
    TEACHING = "teaching"
    """The simulated teacher holds the tool (commands and resets are refused)."""
    IMPEDANCE = "impedance"
    """Following the latest IMPEDANCE command."""
    HOLD = "hold"
    """The latest command was HOLD, or commands stopped coming: holding the tool still."""


class CommandInbox:
    """The latest accepted command, written on Zenoh's threads and read by the loop.

    Parameters
    ----------
    frame_id
        The robot's base frame; commands in another frame are rejected.
    mass_kg, timestep_s
        Tool mass and physics time step, for the stability check of the gains.

    Attributes
    ----------
    version
        Number of commands accepted so far; the loop compares it without the lock to see
        whether a new one came.
    teaching
        Set by the loop while the teacher holds the tool; commands are then rejected.
    """

    def __init__(self, frame_id: str, mass_kg: float, timestep_s: float) -> None:
        self.frame_id = frame_id
        self._stiffness_limit = mass_kg / timestep_s**2
        self._damping_limit = mass_kg / timestep_s
        self._lock = threading.Lock()
        self._latest: ImpedanceCommand | None = None
        self._rejected: dict[str, int] = {}
        self.version = 0
        self.teaching = False

    def receive(self, payload: bytes) -> None:
        """Decode, check and keep one command (a Zenoh callback: never raises, never waits)."""
        try:
            command = deserialize_command(payload)
        except BadMessageError as exc:
            self._reject("bad_payload", str(exc))
            return
        if command.frame_id != self.frame_id:
            self._reject(
                "wrong_frame",
                f"command in frame {command.frame_id!r}, the robot's base frame is "
                f"{self.frame_id!r}",
            )
            return
        stiffness = np.linalg.norm(np.reshape(command.stiffness_n_m, (3, 3)), ord=2)
        damping = np.linalg.norm(np.reshape(command.damping_n_s_m, (3, 3)), ord=2)
        if stiffness > self._stiffness_limit or damping > self._damping_limit:
            self._reject(
                "unstable_gains",
                f"|K| = {stiffness:.4g} N/m, |D| = {damping:.4g} N s/m exceed the controller's "
                f"stable limits {self._stiffness_limit:.4g} N/m, {self._damping_limit:.4g} N s/m",
            )
            return
        if self.teaching:
            self._reject("teaching", "the simulated teacher holds the tool")
            return
        with self._lock:
            self._latest = command
            self.version += 1

    def _reject(self, kind: str, message: str) -> None:
        with self._lock:
            count = self._rejected.get(kind, 0) + 1
            self._rejected[kind] = count
        if count == 1:
            logger.warning("sim robot: command rejected (%s): %s", kind, message)

    def latest(self) -> tuple[int, ImpedanceCommand | None]:
        """The number of accepted commands and the latest of them."""
        with self._lock:
            return self.version, self._latest

    def rejected(self) -> dict[str, int]:
        """Rejected commands so far, by kind."""
        with self._lock:
            return dict(self._rejected)


class CommandAges:
    """The ages of the last ``capacity`` IMPEDANCE commands taken up, a fixed ring.

    Used by the physics loop only (no lock). An age is ``robot_now_ns - stamp_ns``, the
    robot's clock when the loop takes the command up minus the command's header stamp
    (the pose it answers); a command is taken up at the start of a sample period, so with
    the simulated robot an age is a whole number of periods (0: it came before the period
    after its pose began).
    """

    def __init__(self, capacity: int = 10_000) -> None:
        self._ages_ms = np.zeros(capacity, dtype=np.float64)
        self._count = 0

    def add(self, age_ns: int) -> None:
        """Keep one age (the oldest is dropped when the ring is full)."""
        self._ages_ms[self._count % self._ages_ms.size] = age_ns * 1e-6
        self._count += 1

    def clear(self) -> None:
        """Forget every age."""
        self._count = 0

    def summary(self) -> dict[str, float | int | None]:
        """``{"count", "p50", "p90", "p99", "max"}``: milliseconds over the kept ages.

        ``count`` is every age since the last :meth:`clear` (the percentiles and the maximum
        cover the last ``capacity`` of them); nearest-rank percentiles, so each is an age
        that occurred; ``None`` when there is none.
        """
        kept = self._ages_ms[: min(self._count, self._ages_ms.size)]
        if kept.size == 0:
            return {"count": 0, "p50": None, "p90": None, "p99": None, "max": None}
        p50, p90, p99 = np.percentile(kept, [50, 90, 99], method="inverted_cdf")
        return {
            "count": self._count,
            "p50": float(p50),
            "p90": float(p90),
            "p99": float(p99),
            "max": float(kept.max()),
        }


def command_expired(
    counts: dict[str, int], waited_steps: int, timeout_steps: float, timeout_ms: float
) -> bool:
    """Whether the command followed is older than the timeout; counts (and once logs) it.

    ``counts["timeouts"]`` goes up by one each time; the first says so in the log.
    """
    if waited_steps <= timeout_steps:
        return False
    if counts["timeouts"] == 0:
        logger.warning(
            "sim robot: no command for %g ms: stopped following, holding the tool", timeout_ms
        )
    counts["timeouts"] += 1
    return True


class ImpedanceLaw:
    """``F = K (x* - x) - D xdot`` of one command, applied at every physics step.

    Parameters
    ----------
    cell
        The cell whose tool it drives.
    command
        An IMPEDANCE command (set-point in metres, ``K`` in N/m, ``D`` in N s/m, base frame).
    """

    def __init__(self, cell: Cell, command: ImpedanceCommand) -> None:
        self.cell = cell
        self.command = command

    def run_period(self, steps: int, accumulate: Callable[[], None]) -> None:
        """Run ``steps`` physics steps, the force recomputed before each, then ``accumulate()``."""
        cell = self.cell
        position, velocity, ctrl, step = (
            cell.position_m,
            cell.velocity_m_s,
            cell.force_command_n,
            cell.step,
        )
        sx, sy, sz = self.command.setpoint_m
        k0, k1, k2, k3, k4, k5, k6, k7, k8 = self.command.stiffness_n_m
        d0, d1, d2, d3, d4, d5, d6, d7, d8 = self.command.damping_n_s_m
        for _ in range(steps):
            x, y, z = position.tolist()
            vx, vy, vz = velocity.tolist()
            ex, ey, ez = sx - x, sy - y, sz - z
            ctrl[:] = (
                k0 * ex + k1 * ey + k2 * ez - (d0 * vx + d1 * vy + d2 * vz),
                k3 * ex + k4 * ey + k5 * ez - (d3 * vx + d4 * vy + d5 * vz),
                k6 * ex + k7 * ey + k8 * ez - (d6 * vx + d7 * vy + d8 * vz),
            )
            step()
            accumulate()


#: Stiffness of the robot's position hold, N/m (the executor's stiff axes' default).
HOLD_STIFFNESS_N_M = 500.0
#: Damping ratio of the position hold (critically damped: no overshoot).
HOLD_DAMPING_RATIO = 1.0


def hold_law(cell: Cell, stamp_ns: int, execution_id: str = "") -> ImpedanceLaw:
    """The robot's own stop: hold the tool where it is now (a protective stop).

    ``F = k (x_h - x) - d xdot`` isotropic, ``k`` = :data:`HOLD_STIFFNESS_N_M`, ``d`` critically
    damped for the tool's mass, ``x_h`` the tool centre when the hold began. A real
    controller brakes and holds its pose on a stop; letting go instead (no force) lets a tool
    that was pressing into a workpiece spring back and drift (about 3 mm/s measured here).
    """
    k = HOLD_STIFFNESS_N_M
    d = 2.0 * HOLD_DAMPING_RATIO * float(np.sqrt(k * cell.mass_kg))
    x, y, z = (float(v) for v in cell.position_m)
    command = ImpedanceCommand(
        stamp_ns=stamp_ns,
        frame_id=cell.params.frame_id,
        mode=CommandMode.HOLD,
        setpoint_m=(x, y, z),
        stiffness_n_m=(k, 0.0, 0.0, 0.0, k, 0.0, 0.0, 0.0, k),
        damping_n_s_m=(d, 0.0, 0.0, 0.0, d, 0.0, 0.0, 0.0, d),
        execution_id=execution_id,
    )
    return ImpedanceLaw(cell, command)


def coast(cell: Cell, steps: int, accumulate: Callable[[], None]) -> None:
    """Run ``steps`` physics steps with no commanded force, then ``accumulate()`` each."""
    cell.force_command_n[:] = 0.0
    step = cell.step
    for _ in range(steps):
        step()
        accumulate()


__all__ = [
    "CommandAges",
    "CommandInbox",
    "ImpedanceLaw",
    "RobotMode",
    "coast",
    "command_expired",
    "hold_law",
]
