"""The peg robot: the cell with orientation as a ROS 2 robot on rmw_zenoh (``cprim sim robot``).

``cprim sim robot --scene peg-chamfer`` (or ``peg-square``, ``plate-tilted``) runs
:class:`PegRobot`: the same bus as :class:`~services.sim.robot.SimRobot`
(:class:`~services.sim.robot_bus.RobotBus`: ``ft_sensor/wrench`` with the torque,
``tcp_pose`` with the orientation, ``impedance/command`` of either version, ``sim/reset``
and ``sim/status``), the same clock and pacing, the same command timeout and faults. Per
sample period it takes up the latest command (:class:`~services.sim.robot_peg_control.
PegCommandInbox`), runs the period's physics steps with its law
(:class:`~services.sim.robot_peg_control.PoseLaw`: a version-2 command's 6-D law, a
version-1 command's position law with the orientation held where it was when the robot
began following, a HOLD's or a timeout's pose hold, or no force when idle), answers the
queries and publishes the state (:class:`~services.sim.robot_peg_state.PegSensorStream`).

**Teaching** (``--teach N``, :mod:`services.sim.robot_peg_teach`): ``cprim sim demonstrate``'s
demonstrations, recorded physics replayed on the robot's clock between teach events; commands
and resets are refused meanwhile; then the peg is at rest and the robot follows commands.

**Reset** (:func:`~services.sim.robot_peg_state.parse_peg_reset`): the reply is ``{"scene",
"position_m", "orientation_xyzw", "tip_m", "tilt_deg", "stamp_ns"}``, the tool origin (what
``tcp_pose`` carries), its orientation, the tip, the tilt from the goal axis.

**Status**: the 3-D robot's keys and the peg's (:mod:`services.sim.robot_peg_status`:
``position_m``, ``orientation_xyzw``, ``tip_m``, the velocities, the commanded wrench, the
distance and the angles to the goal), ``command_version`` (of the command followed, or
``null``), ``command_versions`` ``[1, 2]`` and ``teaching`` (``null``, or the session's
progress, :meth:`~services.sim.robot_peg_teach.PegTeachSession.status`; the pose and
velocities are then the replayed samples').
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from cprim.services.errors import InvalidArgumentError, SimulationError
from cprim.services.robotbus import keys
from cprim.services.robotbus.messages import CommandMode
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import Mode
from cprim.services.sim.errors import RequestError
from cprim.services.sim.params import (
    CellParams,
    RobotParams,
    SensorParams,
    StyledTeacher,
    TeacherParams,
)
from cprim.services.sim.peg import PegCell, PegCellParams
from cprim.services.sim.peg_scenes import PegScene, build_peg_scene
from cprim.services.sim.robot_bus import RobotBus
from cprim.services.sim.robot_control import CommandAges, RobotMode, command_expired
from cprim.services.sim.robot_peg_control import (
    PegCommandInbox,
    PoseLaw,
    hold_pose_law,
    moving_mass_kg,
    smallest_inertia_kg_m2,
)
from cprim.services.sim.robot_peg_state import PegResetTarget, PegSensorStream, parse_peg_reset
from cprim.services.sim.robot_peg_status import angle_to_goal_deg, peg_status
from cprim.services.sim.robot_peg_teach import (
    PegTaughtDemonstration,
    PegTeachSession,
    teach_session,
)
from cprim.services.sim.robot_services import LoopRequest, teaching_refusal

logger = logging.getLogger("cprim.sim.robot")

#: Behind its schedule by more than this (wall seconds), the loop stops catching up.
MAX_LAG_S = 0.25


class PegRobot:
    """The simulated robot of a peg scene (module docstring); :meth:`open`, then :meth:`run`.

    Parameters
    ----------
    robot, scene
        The robot's name and the peg scene (:data:`services.sim.peg_scenes.PEG_SCENES`).
    params, cell_params, sensor, teacher
        As :class:`~services.sim.robot.SimRobot`; of ``cell_params`` the peg cell takes
        ``mu``, ``timestep_s`` and ``frame_id`` (the tool's mass and radius are the peg's);
        the teacher's demonstrations are :func:`~services.sim.peg_session.peg_plans`'.
    mode, listen, connect, security
        The Zenoh session.
    on_taught
        Called on the loop's thread after each demonstration.

    Raises
    ------
    ServiceError
        A bad robot name or endpoint, an unknown peg scene, a sensor rate that does not fit
        the time step, ``exit_after_teach`` without ``teach``.
    """

    def __init__(
        self,
        robot: str = "sim_robot",
        scene: str = "peg-chamfer",
        *,
        params: RobotParams | None = None,
        cell_params: CellParams | None = None,
        sensor: SensorParams | None = None,
        mode: Mode = "peer",
        listen: list[str] | None = None,
        connect: list[str] | None = None,
        security: BusSecurity | None = None,
        teacher: TeacherParams | StyledTeacher | None = None,
        on_taught: Callable[[PegTaughtDemonstration], None] | None = None,
    ) -> None:
        self.robot = keys.check_robot(robot)
        self.params = params = params or RobotParams()
        cell = cell_params or CellParams()
        self.cell_params = PegCellParams(
            mu=cell.mu, timestep_s=cell.timestep_s, frame_id=cell.frame_id
        )
        if mode not in ("peer", "client"):
            raise InvalidArgumentError(f"invalid mode {mode!r}: peer or client")
        if params.exit_after_teach and not params.teach:
            raise InvalidArgumentError("--exit-after-teach needs --teach N (N >= 1)")
        self.bus = RobotBus(self.robot, mode, list(listen or []), list(connect or []), security)
        self._scene = build_peg_scene(scene)
        self._cell = PegCell(self._scene, self.cell_params)
        self._dt_s = self._cell.timestep_s
        rng = np.random.default_rng(np.random.SeedSequence([params.seed, 1]))
        sensor = sensor or SensorParams()
        self._sensor = PegSensorStream(self._cell, sensor, self.cell_params.frame_id, rng)
        self._steps_per_sample = self._sensor.steps_per_sample
        tip, orientation = self._scene.spread(0)
        self._rest = (self._cell.lowered(tip, orientation), np.asarray(orientation, float))
        self._inbox = PegCommandInbox(
            self.cell_params.frame_id,
            moving_mass_kg(self._cell),
            smallest_inertia_kg_m2(self._cell),
            self._dt_s,
        )
        self._teach = teach_session(params, self._scene, self.cell_params, teacher, sensor)
        self._on_taught = on_taught
        self.taught: list[PegTaughtDemonstration] = []
        self._inbox.teaching = self._teach is not None
        self._requests: queue.SimpleQueue[LoopRequest] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._mode = RobotMode.IDLE if self._teach is None else RobotMode.TEACHING
        self._law: PoseLaw | None = None
        self._seen_version = 0
        self._command_step = 0
        self._ages = CommandAges()
        self._timeout_steps = params.command_timeout_ms / 1e3 / self._dt_s
        self._steps = 0
        self._t0_ns = 0
        self._counts = {"timeouts": 0, "faults": 0, "taught": 0}
        self.lag_s = 0.0
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None

    # -- the bus and the services (any thread) ------------------------------------------

    def open(self) -> None:
        """Open the session and declare the publishers, the subscriber and the services."""
        self.bus.open(self._inbox, self)

    def close(self) -> None:
        """Stop the loop if it runs on its own thread, then the teaching, then the bus."""
        self.request_stop()
        if self._thread is not None:
            self._thread.join(timeout=10.0)
            self._thread = None
        if self._teach is not None:
            self._teach.close()
        self.bus.close()

    def current_scene(self) -> PegScene:
        """The scene now."""
        return self._scene

    def parse_reset(self, payload: bytes | None) -> PegResetTarget:
        """Check a reset payload (:func:`~.robot_peg_state.parse_peg_reset`)."""
        return parse_peg_reset(payload, self._scene, self.cell_params)

    def is_teaching(self) -> bool:
        """Whether a teaching session runs (commands and resets are refused)."""
        return self._teach is not None

    def post(self, request: LoopRequest) -> None:
        """Hand a request to the loop (answered at the end of the current sample period)."""
        self._requests.put(request)
        if self._stop.is_set():
            request.abandon("the robot is stopping")

    def request_stop(self) -> None:
        """Ask the loop to stop after the current sample period (any thread, signals)."""
        self._stop.set()

    # -- the loop ------------------------------------------------------------------------

    def start(self) -> PegRobot:
        """Run the loop on a thread of its own (see :meth:`run`); returns ``self``."""
        self._thread = threading.Thread(target=self._run_caught, name="cprim-sim-peg-robot")
        self._thread.start()
        return self

    def _run_caught(self) -> None:
        try:
            self.run()
        except BaseException as exc:
            self.error = exc
            logger.exception("sim robot: the loop failed")

    def run(self) -> None:
        """Run the loop on this thread until :meth:`request_stop` (or the end of teaching)."""
        if self._teach is not None:
            self._teach.start()
        rtf = self.params.real_time_factor
        period_wall_s = self._steps_per_sample * self._dt_s / rtf
        self._t0_ns = time.time_ns()
        self._place(*self._rest)
        self._publish_state()
        wall0, periods, warned = time.perf_counter(), 0, False
        try:
            while not self._stop.is_set():
                self._take_up_command()
                self._advance()
                self._end_of_period()
                periods += 1
                delay = wall0 + periods * period_wall_s - time.perf_counter()
                if delay > 0.0:
                    self.lag_s = 0.0
                    time.sleep(delay)
                    continue
                self.lag_s = -delay
                if -delay > MAX_LAG_S:
                    wall0 -= delay
                    if not warned:
                        warned = True
                        logger.warning(
                            "sim robot: the loop cannot keep up with real-time factor %g", rtf
                        )
        finally:
            self._stop.set()
            while True:
                try:
                    self._requests.get_nowait().abandon("the robot is stopping")
                except queue.Empty:
                    break

    def _stamp_ns(self) -> int:
        return self._t0_ns + round(self._steps * self._dt_s * 1e9)

    def _place(self, tip_m: np.ndarray, orientation_xyzw: np.ndarray) -> None:
        self._cell.reset(tip_m, orientation_xyzw)
        self._cell.apply_wrench(np.zeros(3), np.zeros(3))
        self._sensor.restart()

    def _idle(self) -> None:
        self._mode = RobotMode.IDLE if self._teach is None else RobotMode.TEACHING
        self._law = None
        self._seen_version = self._inbox.version

    def _take_up_command(self) -> None:
        if self._teach is not None:
            return
        inbox = self._inbox
        if inbox.version != self._seen_version:
            version, law = inbox.latest()
            self._seen_version = version
            self._command_step = self._steps
            if law is not None and law.mode is CommandMode.IMPEDANCE:
                self._ages.add(self._stamp_ns() - law.stamp_ns)
                if law.version == 1:  # hold the orientation a version-1 executor cannot see
                    held = self._cell.orientation_xyzw
                    if self._law is not None and self._law.version == 1:
                        held = self._law.setpoint_xyzw  # still following: the same hold
                    law = law.holding(held)
                self._law = law
                self._mode = RobotMode.IMPEDANCE
            elif self._mode is not RobotMode.HOLD:
                self._hold()
        elif self._mode is RobotMode.IMPEDANCE and command_expired(
            self._counts,
            self._steps - self._command_step,
            self._timeout_steps,
            self.params.command_timeout_ms,
        ):
            self._hold()

    def _hold(self) -> None:
        self._law = hold_pose_law(self._cell, self._stamp_ns())
        self._mode = RobotMode.HOLD

    def _advance(self) -> None:
        cell, steps, accumulate = self._cell, self._steps_per_sample, self._sensor.accumulate
        if self._law is not None:  # never while teaching: the teacher holds the peg
            self._law.run_period(cell, steps, accumulate)
        elif self._teach is None:
            cell.set_damping(0.0, 0.0)
            cell.apply_wrench(np.zeros(3), np.zeros(3))
            for _ in range(steps):
                cell.step()
                accumulate()
        self._steps += steps

    def _end_of_period(self) -> None:
        try:
            self._cell.check()
        except SimulationError as exc:
            logger.error("sim robot: %s; the peg is put back at rest", exc)
            self._counts["faults"] += 1
            self._idle()
            self._place(*self._rest)
        while True:
            try:
                self._requests.get_nowait().execute()
            except queue.Empty:
                break
        if self._teach is None or not self._teach_period(self._teach):
            self._publish_state()

    def _teach_period(self, teach: PegTeachSession) -> bool:
        """The period's teaching: whether it published the state (a replayed sample)."""
        outcome = teach.period(self._cell, self.bus, self._stamp_ns(), self._steps * self._dt_s)
        self._counts["faults"] += outcome.skipped
        if outcome.taught is not None:
            self._sensor.restart()  # the peg is at rest where the recording ended
            self.taught.append(outcome.taught)
            self._counts["taught"] += 1
            if self._on_taught is not None:
                self._on_taught(outcome.taught)
        if outcome.over:
            self._teach = None
            self._inbox.teaching = False
            self._idle()
            if self.params.exit_after_teach:
                self._stop.set()
        return outcome.published

    def _publish_state(self) -> None:
        self.bus.put_state(self._sensor.sample(self._stamp_ns()))

    # -- the services' actions (loop thread) --------------------------------------------

    def reset_in_loop(self, target: PegResetTarget) -> dict[str, Any]:
        """Swap the scene if asked, lower the peg onto the work there, drop any command."""
        if self._teach is not None:
            raise teaching_refusal()
        cell = target.cell or self._cell
        try:
            tip = cell.lowered(target.tip_m, target.orientation_xyzw)
        except SimulationError as exc:
            if target.cell is None:
                self._place(*self._rest)  # lowered() moved the peg
            raise RequestError(f"start_m: {exc}", "start_m") from None
        if target.cell is not None:
            self._cell, self._scene = target.cell, target.scene
            self._sensor.attach(target.cell)
        self._rest = (tip, np.asarray(target.orientation_xyzw, dtype=np.float64))
        self._place(*self._rest)
        self._idle()
        self._ages.clear()
        return {
            "scene": self._scene.name,
            "position_m": self._cell.sensor_m.tolist(),
            "orientation_xyzw": self._cell.orientation_xyzw.tolist(),
            "tip_m": self._cell.tip_m.tolist(),
            "tilt_deg": self._scene.tilt_deg(self._cell.orientation_xyzw),
            "stamp_ns": self._stamp_ns(),
        }

    def status_in_loop(self) -> dict[str, Any]:
        """The status body (module docstring)."""
        return {
            "robot": self.robot,
            "scene": self._scene.name,
            "mode": str(self._mode),
            **peg_status(self._cell, self._scene),
            "stamp_ns": self._stamp_ns(),
            "commands": self._inbox.version,
            "rejected": self._inbox.rejected(),
            **self._counts,
            "lag_s": self.lag_s,
            "command_age_ms": self._ages.summary(),
            "command_version": None if self._law is None else (self._law.version or None),
            "command_versions": [1, 2],
            "teaching": None if self._teach is None else self._teach.status(),
        }


__all__ = ["MAX_LAG_S", "PegRobot", "angle_to_goal_deg"]
