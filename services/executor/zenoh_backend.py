"""The Zenoh backend: run a primitive on a robot through the robot bus (:mod:`services.robotbus`).

The robot (real, or ``cprim sim robot``) publishes ``ft_sensor/wrench`` and ``tcp_pose`` at
about 100 Hz (base frame, stamps on its clock) and runs ``F = K (x* - x) - D xdot`` at its
own rate with the latest ``impedance/command``. :class:`ZenohRobot` is the executor's end:

- **State**: :class:`~services.executor.robot_state.StateListener` (the latest pose and
  wrench, the velocity fitted over 80 ms of poses, decode errors counted).
- **Loop** (:meth:`ZenohRobot.execute`): wait for a new pose (at most until the state is
  ``stale_s`` old), :meth:`~services.executor.control.ImpedanceController.advance`, and
  publish an IMPEDANCE command (set-point, ``K`` and ``D`` row-major, stamped with the pose's
  stamp, so on the robot's clock). When a stop rule fires, when neither a new pose nor a new
  wrench came within ``stale_s`` (``stale_state``), or on an interruption, it publishes HOLD
  (:data:`HOLD_REPEATS` times) and returns a :class:`RemoteExecution`.
- **6-D primitives** (a version-2 record with a rotational part) run in
  :mod:`services.executor.zenoh6d` on the same link: :meth:`ZenohRobot.command_v2` publishes
  ``ImpedanceCommandV2`` on ``impedance/command`` under its own type's key.
- **Simulated robots** also answer ``<robot>/sim/reset`` and ``<robot>/sim/status``
  (:meth:`ZenohRobot.reset`, :meth:`ZenohRobot.status`); a real robot has neither.
"""

from __future__ import annotations

import contextlib
import json
import os
import threading
import time
from dataclasses import dataclass
from types import TracebackType
from typing import Any

import zenoh

from cprim.schemas.arrays import FloatArray
from cprim.services.executor.backend import Execution
from cprim.services.executor.control import ImpedanceController, StopReason
from cprim.services.executor.errors import RobotLinkError
from cprim.services.executor.robot_state import RobotState, StateListener
from cprim.services.robotbus.keys import (
    COMMAND,
    COMMAND_V2_TYPE,
    publish_key,
    reset_key,
    status_key,
)
from cprim.services.robotbus.messages import (
    CommandMode,
    ImpedanceCommand,
    ImpedanceCommandV2,
    serialize_command,
    serialize_command_v2,
)
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import Mode, RmwPublisher, open_session

#: HOLD is published this many times at a stop (a lost sample must not leave it following).
HOLD_REPEATS = 3
_NS = 1e-9
_ZEROS9 = (0.0,) * 9


@dataclass(frozen=True)
class RemoteExecution(Execution):
    """An :class:`~services.executor.backend.Execution` on a robot over Zenoh.

    Attributes
    ----------
    final_orientation_xyzw
        Shape (4,): the tool's orientation at the stop.
    stamp_ns
        Stamp of the last state, nanoseconds, robot clock.
    """

    final_orientation_xyzw: FloatArray | None = None
    stamp_ns: int = 0


class ZenohRobot:
    """The executor's end of one robot's bus (see the module docstring).

    Parameters
    ----------
    session
        An open Zenoh session that reaches the robot (peers do not route for each other:
        connect to the robot's own endpoint).
    robot
        The robot's name (its namespace).
    where
        How to name the session's endpoints in messages.
    velocity_window_s
        Time span of poses the velocity is fitted over, seconds.
    owns_session
        Close the session in :meth:`close`.
    """

    def __init__(
        self,
        session: zenoh.Session,
        robot: str,
        *,
        where: str = "the robot bus",
        velocity_window_s: float = 0.08,
        owns_session: bool = False,
    ) -> None:
        self.session = session
        self.robot = robot
        self.where = where
        self._owns = owns_session
        self.state = StateListener(session, robot, where=where, velocity_window_s=velocity_window_s)
        self._publisher = RmwPublisher(session, publish_key(robot, COMMAND), os.urandom(16))
        self._publisher_v2 = RmwPublisher(
            session, publish_key(robot, COMMAND, ros_type=COMMAND_V2_TYPE), os.urandom(16)
        )
        self.commands_sent = 0

    @classmethod
    def connect(
        cls,
        robot: str,
        *,
        connect: list[str],
        listen: list[str] | None = None,
        mode: Mode = "peer",
        velocity_window_s: float = 0.08,
        security: BusSecurity | None = None,
    ) -> ZenohRobot:
        """Open a session on explicit endpoints and attach to ``robot`` (closes it on close).

        ``security``: the executor's credentials on a secured router.

        Raises
        ------
        ConfigError, InvalidArgumentError
            If Zenoh refuses the session (or the credentials), or an endpoint or the robot's
            name is malformed.
        """
        session = open_session(mode, listen or [], connect, security)
        where = ", ".join(connect + (listen or [])) or "(no endpoint)"
        try:
            return cls(
                session, robot, where=where, velocity_window_s=velocity_window_s, owns_session=True
            )
        except BaseException:
            session.close()  # type: ignore[no-untyped-call]
            raise

    def __enter__(self) -> ZenohRobot:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Undeclare the subscribers and the publisher (and close an owned session)."""
        self.state.close()
        self._publisher.undeclare()
        self._publisher_v2.undeclare()
        if self._owns:
            self.session.close()  # type: ignore[no-untyped-call]

    @property
    def decode_errors(self) -> int:
        """State samples that did not decode so far."""
        return self.state.decode_errors

    def first_state(self, timeout_s: float, *, after_stamp_ns: int = 0) -> RobotState:
        """The first state (stamped at or after ``after_stamp_ns``), or one line.

        Raises
        ------
        RobotLinkError
            ``no state from robot R on ENDPOINTS within T s``.
        """
        state = self.state.wait_state(timeout_s, after_stamp_ns=after_stamp_ns)
        if state is None:
            raise RobotLinkError(
                f"no state from robot {self.robot} on {self.where} within {timeout_s:g} s: "
                "is it running, and publishing ft_sensor/wrench and tcp_pose?"
            )
        return state

    def command(self, command: ImpedanceCommand) -> None:
        """Publish one command on ``impedance/command``."""
        self._publisher.put(serialize_command(command))
        self.commands_sent += 1

    def command_v2(self, command: ImpedanceCommandV2) -> None:
        """Publish one 6-D command on ``impedance/command`` (the ``ImpedanceCommandV2`` key)."""
        self._publisher_v2.put(serialize_command_v2(command))
        self.commands_sent += 1

    def hold(self, frame_id: str, stamp_ns: int, position_m: FloatArray, execution_id: str) -> None:
        """Publish HOLD :data:`HOLD_REPEATS` times (the robot stops following and holds)."""
        x, y, z = (float(v) for v in position_m)
        hold = ImpedanceCommand(
            stamp_ns, frame_id, CommandMode.HOLD, (x, y, z), _ZEROS9, _ZEROS9, execution_id
        )
        for _ in range(HOLD_REPEATS):
            self.command(hold)

    def execute(
        self,
        controller: ImpedanceController,
        frame_id: str,
        *,
        execution_id: str = "",
        after_stamp_ns: int = 0,
        start_timeout_s: float = 3.0,
        stop_event: threading.Event | None = None,
    ) -> RemoteExecution:
        """Run ``controller`` on the robot from where the tool is until a stop (module docstring).

        Parameters
        ----------
        controller
            The impedance controller (restarted at the first state); its
            ``options.stale_s`` is the stale-state limit.
        frame_id
            The record's base frame (the commands' ``frame_id``).
        execution_id
            Sent with every command.
        after_stamp_ns
            Start from the first state stamped at or after it (the reply to a reset).
        start_timeout_s
            How long to wait for that first state, seconds.
        stop_event
            Set it (e.g. from a signal handler) to stop with ``interrupted``.

        Raises
        ------
        RobotLinkError
            If no state comes within ``start_timeout_s``.
        """
        stale_s = controller.options.stale_s
        state = self.first_state(start_timeout_s, after_stamp_ns=after_stamp_ns)
        start, t0_ns = state.position_m, state.stamp_ns
        controller.start(0.0, start)
        k = tuple(float(v) for v in controller.gains.stiffness_n_m.reshape(9))
        d = tuple(float(v) for v in controller.gains.damping_n_s_m.reshape(9))
        periods = 0
        # A guard against a robot whose clock does not advance (the time limit is by stamps).
        deadline_s = time.monotonic() + 2.0 * controller.time_limit_s + 5.0
        try:
            while controller.stop_reason is None:
                if stop_event is not None and stop_event.is_set():
                    controller.stop(StopReason.INTERRUPTED)
                    break
                if time.monotonic() > deadline_s:
                    controller.stop(StopReason.TIME_LIMIT)
                    break
                new = self.state.wait_state(stale_s, after_seq=state.seq, since_ns=t0_ns)
                if new is None or self.state.stale(stale_s):
                    controller.stop(StopReason.STALE_STATE)
                    break
                state = new
                setpoint = controller.advance(
                    (state.stamp_ns - t0_ns) * _NS,
                    state.position_m,
                    state.velocity_m_s,
                    state.force_n,
                )
                if setpoint is None:
                    break
                x, y, z = (float(v) for v in setpoint)
                self.command(
                    ImpedanceCommand(
                        state.stamp_ns,
                        frame_id,
                        CommandMode.IMPEDANCE,
                        (x, y, z),
                        k,
                        d,
                        execution_id,
                    )
                )
                periods += 1
        finally:
            self.hold(frame_id, state.stamp_ns, state.position_m, execution_id)
        return RemoteExecution(
            stop_reason=controller.stop_reason or StopReason.INTERRUPTED,
            start_m=start,
            final_m=state.position_m,
            duration_s=(state.stamp_ns - t0_ns) * _NS,
            peak_force_n=controller.peak_force_n,
            periods=periods,
            held_periods=controller.held_periods,
            final_orientation_xyzw=state.orientation_xyzw,
            stamp_ns=state.stamp_ns,
        )

    # The simulated robot's services ------------------------------------------------------
    def _query(
        self, key: str, payload: dict[str, Any] | None, timeout_s: float
    ) -> dict[str, Any] | None:
        # The first reply as a JSON object; None if no queryable answered.
        body = json.dumps(payload).encode() if payload is not None else None
        replies = list(self.session.get(key, payload=body, timeout=timeout_s))
        if not replies:
            return None
        reply = replies[0]
        if reply.ok is None:
            text = reply.err.payload.to_bytes().decode("utf-8", "replace") if reply.err else ""
            with contextlib.suppress(ValueError, KeyError, TypeError):
                text = str(json.loads(text)["error"])
            raise RobotLinkError(f"robot {self.robot} refused {key}: {' '.join(text.split())}")
        try:
            answer = json.loads(reply.ok.payload.to_bytes())
        except ValueError:
            answer = None
        if not isinstance(answer, dict):
            raise RobotLinkError(f"robot {self.robot}: the reply to {key} is not a JSON object")
        return answer

    def reset(
        self,
        *,
        start_m: FloatArray | None = None,
        random: dict[str, int] | None = None,
        scene: str | None = None,
        orientation_xyzw: list[float] | None = None,
        timeout_s: float = 10.0,
    ) -> dict[str, Any]:
        """Put a simulated robot's tool at rest at a start (``sim/reset``).

        Give ``start_m`` (shape (3,), metres, base frame) or ``random``
        (``{"count", "seed", "index"}``); ``scene`` swaps the workpiece;
        ``orientation_xyzw`` the start's orientation (a peg robot, with ``start_m``). Returns
        the reply ``{"scene", "position_m", "stamp_ns", ...}``: state stamped at or after
        ``stamp_ns`` is after the reset.

        Raises
        ------
        RobotLinkError
            If the robot has no reset service (a real robot), or refused the reset.
        """
        payload: dict[str, Any] = {}
        if start_m is not None:
            payload["start_m"] = [float(v) for v in start_m]
        if random is not None:
            payload["random"] = random
        if scene is not None:
            payload["scene"] = scene
        if orientation_xyzw is not None:
            payload["orientation_xyzw"] = [float(v) for v in orientation_xyzw]
        key = reset_key(self.robot)
        answer = self._query(key, payload, timeout_s)
        if answer is None:
            raise RobotLinkError(
                f"robot {self.robot} has no {key} service on {self.where} (a real robot?): "
                "--starts, --start and --scene need a simulated robot (cprim sim robot)"
            )
        return answer

    def status(self, timeout_s: float = 5.0) -> dict[str, Any] | None:
        """A simulated robot's ``sim/status`` (``None`` for a robot without one).

        The reply: ``{"robot", "scene", "mode", "position_m", "distance_to_goal_m",
        "stamp_ns", "commands", "rejected"}``.
        """
        return self._query(status_key(self.robot), None, timeout_s)


__all__ = ["HOLD_REPEATS", "RemoteExecution", "RobotState", "ZenohRobot"]
