"""The simulated robot: the MuJoCo cell as a long-running ROS 2 robot on rmw_zenoh.

:class:`SimRobot` runs one physics loop, paced against the wall clock (``real_time_factor``
robot seconds per wall second). Per sample period (``1 / rate_hz``, 10 ms by default) it

1. takes up the executor's latest command (:class:`~services.sim.robot_control.
   CommandInbox`, filled on Zenoh's threads), or drops it after ``command_timeout_ms`` of
   robot time without a new one;
2. runs the period's physics steps (1 kHz by default), the force recomputed at every step:
   the teacher's ``push - c v`` while teaching, ``K (x* - x) - D xdot`` with an IMPEDANCE
   command, a position hold on HOLD or after the timeout
   (:func:`~services.sim.robot_control.hold_law`), none while idle;
3. at the period's end, does what query handlers asked (resets, status), begins the next
   demonstration of a teaching session (reset, ``start`` event), publishes
   ``ft_sensor/wrench`` and ``tcp_pose`` (:class:`~services.sim.streaming.SensorStream`),
   and ends a demonstration whose end rule fired (``stop`` event);
4. sleeps until the period's wall-clock deadline.

**Clock.** ``t0_ns = time.time_ns()`` when the loop starts; a header stamp is ``t0_ns +
round(sim_time_s * 1e9)``, ``sim_time_s`` the physics steps since then times the time step
(resets do not rewind it): epoch-like, strictly increasing, shared by state and teach
events. The command timeout is measured on this clock too (``command_timeout_ms`` of robot
time; at ``real_time_factor`` F it is ``1 / F`` as long in wall time), like everything the
executor does against the robot's state stream. A command is taken up at the start of the
next sample period: up to one period of latency, as a real robot's communication cycle.
Each IMPEDANCE command's age when taken up (robot clock now minus its stamp, the stamp of
the pose it answers) is kept for the status's ``command_age_ms``
(:class:`~services.sim.robot_control.CommandAges`).

**Faults.** If the physics diverges (a bad acceleration, a non-finite state) the robot drops
the command (or discards the running demonstration with a ``discard`` event), puts the tool
at rest at its last reset position, counts a fault and keeps going.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import InvalidArgumentError, ServiceError, SimulationError
from cprim.services.robotbus import keys
from cprim.services.robotbus.messages import CommandMode, serialize_teach_event
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import Mode
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import (
    CellParams,
    RobotParams,
    SensorParams,
    StyledTeacher,
    TeacherParams,
)
from cprim.services.sim.robot_bus import RobotBus
from cprim.services.sim.robot_control import (
    CommandAges,
    CommandInbox,
    ImpedanceLaw,
    RobotMode,
    coast,
    command_expired,
    hold_law,
)
from cprim.services.sim.robot_services import (
    LoopRequest,
    ResetTarget,
    parse_reset,
    teaching_refusal,
)
from cprim.services.sim.robot_teach import TaughtDemonstration, TeachSession
from cprim.services.sim.scene import Scene
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.streaming import SensorStream

logger = logging.getLogger("cprim.sim.robot")

#: Behind its schedule by more than this (wall seconds), the loop stops catching up.
MAX_LAG_S = 0.25


class SimRobot:
    """The simulated robot (module docstring); :meth:`open`, then :meth:`run` or :meth:`start`.

    Parameters
    ----------
    robot
        The robot's name: its namespace on the bus.
    scene
        The scene's name (:data:`services.sim.scenes.SCENES`).
    params, cell_params, sensor, teacher
        Robot, cell, sensor and teacher parameters (defaults if ``None``); a
        :class:`~services.sim.params.StyledTeacher` draws each demonstration's teacher and
        sensor (``--teacher human``); the robot reads with the drawn sensor from a
        demonstration's start until the next (its drift from 0 at each start), and with
        ``sensor`` again once the session is over.
    mode, listen, connect
        The Zenoh session: peer or client, endpoints to listen on and to connect to.
    security
        The robot's credentials on a secured router (:mod:`services.robotbus.security`).
    on_taught
        Called on the loop's thread after each demonstration.

    Raises
    ------
    ServiceError
        A bad robot name or endpoint, an unknown scene, a sensor rate that does not fit the
        time step, ``exit_after_teach`` without ``teach``.
    """

    def __init__(
        self,
        robot: str = "sim_robot",
        scene: str = "funnel",
        *,
        params: RobotParams | None = None,
        cell_params: CellParams | None = None,
        sensor: SensorParams | None = None,
        teacher: TeacherParams | StyledTeacher | None = None,
        mode: Mode = "peer",
        listen: list[str] | None = None,
        connect: list[str] | None = None,
        security: BusSecurity | None = None,
        on_taught: Callable[[TaughtDemonstration], None] | None = None,
    ) -> None:
        self.robot = keys.check_robot(robot)
        self.params = params = params or RobotParams()
        self.cell_params = cell_params or CellParams()
        self.sensor_params = sensor or SensorParams()
        if mode not in ("peer", "client"):
            raise InvalidArgumentError(f"invalid mode {mode!r}: peer or client")
        self.bus = RobotBus(self.robot, mode, list(listen or []), list(connect or []), security)
        if params.exit_after_teach and not params.teach:
            raise InvalidArgumentError("--exit-after-teach needs --teach N (N >= 1)")
        self._scene = build_scene(scene, self.cell_params.tool_radius_m)
        self._cell = Cell(self._scene, self.cell_params)
        self._dt_s = self._cell.timestep_s
        # The teacher's pushes use SeedSequence(seed).spawn(N + 1)[1:], as a recorded
        # session does; the sensor noise a generator of its own.
        rng = np.random.default_rng(np.random.SeedSequence([params.seed, 1]))
        self._sensor = SensorStream(self._cell, self.sensor_params, self.cell_params.frame_id, rng)
        self._steps_per_sample = self._sensor.steps_per_sample
        self._rest_m: FloatArray = self._scene.demonstration_starts_m(1)[0]
        self._teach: TeachSession | None = None
        if params.teach:
            self._teach = TeachSession(
                self._scene.demonstration_starts_m(params.teach),
                label=params.label or self._scene.name,
                seed=params.seed,
                teacher=teacher or TeacherParams(),
                rate_hz=self.sensor_params.rate_hz,
                wait_s=params.teach_wait_s,
                pause_s=params.teach_pause_s,
            )
        self._teaching = self._teach is not None
        self._on_taught = on_taught
        self._inbox = CommandInbox(self.cell_params.frame_id, self._cell.mass_kg, self._dt_s)
        self._inbox.teaching = self._teaching
        self._requests: queue.SimpleQueue[LoopRequest] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._mode = RobotMode.TEACHING if self._teaching else RobotMode.IDLE
        self._law: ImpedanceLaw | None = None
        self._seen_version = 0
        self._command_step = 0
        self._ages = CommandAges()
        self._timeout_steps = params.command_timeout_ms / 1e3 / self._dt_s
        self._steps = 0
        self._t0_ns = 0
        self._lesson_ran = False
        self._counts = {"timeouts": 0, "faults": 0, "taught": 0}
        self.lag_s = 0.0
        self.taught: list[TaughtDemonstration] = []
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None

    def open(self) -> None:
        """Open the session and declare the publishers, the subscriber and the services.

        Raises
        ------
        ConfigError
            If Zenoh refuses the session (an endpoint in use or not resolvable).
        """
        self.bus.open(self._inbox, self)

    def close(self) -> None:
        """Stop the loop if it runs on its own thread, then close the bus."""
        self.request_stop()
        if self._thread is not None:
            self._thread.join(timeout=10.0)
            self._thread = None
        self.bus.close()

    # -- what the services see (any thread) ---------------------------------------------

    def current_scene(self) -> Scene:
        """The scene now."""
        return self._scene

    def parse_reset(self, payload: bytes | None) -> ResetTarget:
        """Check a reset payload against the scene now (:func:`~.robot_services.parse_reset`)."""
        return parse_reset(payload, self._scene, self.cell_params)

    def is_teaching(self) -> bool:
        """Whether a teaching session runs (commands and resets are refused)."""
        return self._teaching

    def post(self, request: LoopRequest) -> None:
        """Hand a request to the loop (answered at the end of the current sample period)."""
        self._requests.put(request)
        if self._stop.is_set():
            request.abandon("the robot is stopping")

    # -- the loop ------------------------------------------------------------------------

    def start(self) -> SimRobot:
        """Run the loop on a thread of its own (see :meth:`run`); returns ``self``."""
        self._thread = threading.Thread(target=self._run_caught, name="cprim-sim-robot")
        self._thread.start()
        return self

    def _run_caught(self) -> None:
        try:
            self.run()
        except BaseException as exc:
            self.error = exc
            logger.exception("sim robot: the loop failed")

    def request_stop(self) -> None:
        """Ask the loop to stop after the current sample period (any thread, signals)."""
        self._stop.set()

    def run(self) -> None:
        """Run the loop on this thread until :meth:`request_stop` (or the end of teaching)."""
        rtf = self.params.real_time_factor
        period_wall_s = self._steps_per_sample * self._dt_s / rtf
        self._t0_ns = time.time_ns()
        self._place(self._rest_m)
        self._publish_state(self._t0_ns)
        wall0 = time.perf_counter()
        periods = 0
        sleep, clock, stop = time.sleep, time.perf_counter, self._stop
        warned = False
        try:
            while not stop.is_set():
                self._take_up_command()
                self._advance()
                self._end_of_period()
                periods += 1
                delay = wall0 + periods * period_wall_s - clock()
                if delay > 0.0:
                    self.lag_s = 0.0
                    sleep(delay)
                    continue
                self.lag_s = -delay
                if -delay > MAX_LAG_S:
                    wall0 -= delay  # give up catching up: a new schedule from now
                    if not warned:
                        warned = True
                        logger.warning(
                            "sim robot: the loop cannot keep up with real-time factor %g", rtf
                        )
        finally:
            self._stop.set()
            self._abandon_requests()

    def _abandon_requests(self) -> None:
        while True:
            try:
                self._requests.get_nowait().abandon("the robot is stopping")
            except queue.Empty:
                return

    def _stamp_ns(self) -> int:
        return self._t0_ns + round(self._steps * self._dt_s * 1e9)

    def _place(self, position_m: FloatArray) -> None:
        self._cell.reset(position_m)
        self._sensor.restart()

    def _idle(self) -> None:
        self._mode = RobotMode.TEACHING if self._teaching else RobotMode.IDLE
        self._law = None
        self._seen_version = self._inbox.version

    def _take_up_command(self) -> None:
        if self._teaching:
            return
        inbox = self._inbox
        if inbox.version != self._seen_version:
            version, command = inbox.latest()
            self._seen_version = version
            self._command_step = self._steps
            if command is not None and command.mode is CommandMode.IMPEDANCE:
                self._ages.add(self._stamp_ns() - command.stamp_ns)
                self._law = ImpedanceLaw(self._cell, command)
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
        self._law = hold_law(self._cell, self._stamp_ns())
        self._mode = RobotMode.HOLD

    def _advance(self) -> None:
        lesson = None if self._teach is None else self._teach.lesson
        self._lesson_ran = lesson is not None
        if lesson is not None:
            lesson.run_period(self._sensor.accumulate)
        elif self._law is not None:
            self._law.run_period(self._steps_per_sample, self._sensor.accumulate)
        else:
            coast(self._cell, self._steps_per_sample, self._sensor.accumulate)
        self._steps += self._steps_per_sample

    def _end_of_period(self) -> None:
        stamp_ns = self._stamp_ns()
        now_s = self._steps * self._dt_s
        try:
            self._cell.check()
        except SimulationError as exc:
            self._fault(exc, stamp_ns, now_s)
        while True:
            try:
                self._requests.get_nowait().execute()
            except queue.Empty:
                break
        teach = self._teach
        if teach is not None and teach.due(now_s, self.bus.teach_matched):
            self._begin_demonstration(teach, stamp_ns, now_s)
        self._publish_state(stamp_ns)
        if teach is None:
            return
        if self._lesson_ran and teach.lesson is not None:
            end = teach.lesson.end_after_period()
            if end is not None:
                taught = teach.finish(end, stamp_ns, now_s)
                self._publish_event(stamp_ns, "stop", teach.label)
                self.taught.append(taught)
                self._counts["taught"] += 1
                if self._on_taught is not None:
                    self._on_taught(taught)
        if teach.lesson is None and teach.done(now_s):
            self._teach = None
            self._teaching = self._inbox.teaching = False
            if isinstance(teach.teacher, StyledTeacher):
                self._sensor.retare(self.sensor_params)  # the drawn sensors were the lessons'
            self._idle()
            if self.params.exit_after_teach:
                self._stop.set()

    def _begin_demonstration(self, teach: TeachSession, stamp_ns: int, now_s: float) -> None:
        try:
            lesson = teach.begin(self._cell, stamp_ns)
            if teach.sensor is not None:
                self._sensor.retare(teach.sensor)
        except ServiceError as exc:
            logger.error("sim robot: demonstration %d skipped: %s", teach.next_index + 1, exc)
            teach.abort(now_s)
            self._counts["faults"] += 1
            return
        self._place(lesson.reset_m)
        self._publish_event(stamp_ns, "start", teach.label)

    def _fault(self, exc: SimulationError, stamp_ns: int, now_s: float) -> None:
        logger.error("sim robot: %s; the tool is put back at rest", exc)
        self._counts["faults"] += 1
        teach = self._teach
        if teach is not None and teach.lesson is not None:
            teach.abort(now_s)
            self._lesson_ran = False
            self._publish_event(stamp_ns, "discard", teach.label)
        self._idle()
        self._place(self._rest_m)

    def _publish_state(self, stamp_ns: int) -> None:
        self.bus.put_state(self._sensor.sample(stamp_ns))

    def _publish_event(self, stamp_ns: int, event: str, label: str) -> None:
        payload = serialize_teach_event(stamp_ns, self.cell_params.frame_id, event, label)
        self.bus.put_event(payload)

    # -- the services' actions (loop thread) --------------------------------------------

    def reset_in_loop(self, target: ResetTarget) -> dict[str, Any]:
        """Swap the scene if asked, put the tool at rest at the start, drop any command."""
        if self._teaching:
            raise teaching_refusal()
        if target.cell is not None:
            self._cell = target.cell
            self._scene = target.scene
            self._sensor.attach(target.cell)
        self._place(target.start_m)
        self._rest_m = target.start_m.copy()
        self._idle()
        self._ages.clear()
        return {
            "scene": self._scene.name,
            "position_m": self._cell.position_m.tolist(),
            "stamp_ns": self._stamp_ns(),
        }

    def status_in_loop(self) -> dict[str, Any]:
        """The status body (see :mod:`services.sim.robot_services`)."""
        cell = self._cell
        distance = self._scene.goal.distance_m(cell.position_m)
        return {
            "robot": self.robot,
            "scene": self._scene.name,
            "mode": str(self._mode),
            "position_m": cell.position_m.tolist(),
            "velocity_m_s": cell.velocity_m_s.tolist(),
            "force_command_n": cell.force_command_n.tolist(),
            "distance_to_goal_m": None if math.isnan(distance) else distance,
            "stamp_ns": self._stamp_ns(),
            "commands": self._inbox.version,
            "rejected": self._inbox.rejected(),
            **self._counts,
            "lag_s": self.lag_s,
            "command_age_ms": self._ages.summary(),
            "command_versions": [1],
        }


__all__ = ["MAX_LAG_S", "RobotParams", "SimRobot"]
