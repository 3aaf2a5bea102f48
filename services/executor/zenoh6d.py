"""6-D primitives on a robot over Zenoh: the remote loop of ``ImpedanceController6D``.

A version-2 record with a rotational part (:func:`is_6d`) runs here, on the link of
:class:`~services.executor.zenoh_backend.ZenohRobot` (:func:`services.executor.run.
run_zenoh` dispatches): the robot applies the law of ``ImpedanceCommandV2``
(docs/contracts.md#the-robot-side-of-the-bus), the executor moves the pose set-point of the
record's reference point (:meth:`~services.executor.control6d.ImpedanceController6D.
advance`).

- **Before any motion** (:class:`Remote6D`): the record passes
  :func:`~services.executor.records.check_record_6d` for the robot's frame, the tool's mass
  and rotational inertia and the 1 kHz controller; a simulated robot whose ``sim/status``
  does not list version 2 in ``command_versions`` (a 3-D scene) is refused in one line
  (:class:`~services.executor.errors.RobotLinkError`). A robot without ``sim/status`` (a
  real one) is trusted to follow both versions, as the bus contract says.
- **Loop** (:meth:`Remote6D.execute`): per new pose, the tool-origin state (``tcp_pose``
  and the wrench, torque about the tool origin; velocity and angular velocity fitted,
  :class:`~services.executor.robot_state.StateListener`) moved to the reference point
  (:func:`~services.executor.control6d.at_reference_point`), ``advance``, and one
  ``ImpedanceCommandV2`` stamped with the pose's stamp; at a stop, a stale state or an
  interruption, HOLD (version 2) :data:`~services.executor.zenoh_backend.HOLD_REPEATS` times.
- **Success** (:func:`~services.executor.results.judge_6d`): the issue's seated rule where
  the robot reports the goal (``sim/status``: ``distance_to_goal_m`` and
  ``angle_to_goal_deg``): a normal stop (:data:`~services.executor.results.NORMAL_STOPS`,
  ``turn`` among them) with the reference point within 1 mm of its goal and the
  orientation within 1 degree; a robot without ``sim/status``: a normal stop.

Positions in the results are the reference point's (the peg's tip), base frame.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Any

from cprim.schemas.primitive_v2 import AnyRecord, PrimitiveRecordV2
from cprim.services.executor.control import ControllerOptions, StopReason
from cprim.services.executor.control6d import ImpedanceController6D, PoseState, at_reference_point
from cprim.services.executor.errors import RobotLinkError
from cprim.services.executor.options import RotationOptions
from cprim.services.executor.records import check_record_6d
from cprim.services.executor.results import RunResult, judge_6d
from cprim.services.executor.robot_state import RobotState
from cprim.services.executor.zenoh_backend import HOLD_REPEATS, RemoteExecution, ZenohRobot

#: Default rotational inertia of the tool about the reference point for the record checks,
#: kg m^2: a hand-held tool's (docs/algorithm.md#rotational-execution-parameters).
DEFAULT_INERTIA_KG_M2 = 2e-3
_NS = 1e-9


def is_6d(record: AnyRecord) -> bool:
    """Whether ``record`` needs the 6-D law: a version-2 record with a rotational part."""
    return isinstance(record, PrimitiveRecordV2) and record.rotation is not None


@dataclass(frozen=True)
class RemoteExecution6D(RemoteExecution):
    """A :class:`~services.executor.zenoh_backend.RemoteExecution` of the 6-D law.

    Attributes
    ----------
    peak_torque_nm
        Largest measured torque about the reference point, N m.
    """

    peak_torque_nm: float = 0.0


def _number(status: dict[str, Any] | None, key: str) -> float | None:
    value = None if status is None else status.get(key)
    return float(value) if isinstance(value, int | float) else None


class Remote6D:
    """One 6-D record on one robot: checked, then run from each start (module docstring).

    Parameters
    ----------
    record
        A version-2 record with a rotational part.
    robot
        The connected robot.
    state
        Its first state (the frame the record must be in).
    mass_kg, inertia_kg_m2, period_s
        The tool's mass and rotational inertia about the reference point, and the robot's
        control period, for the checks and the damping.
    options, rotation_options
        The executor's choices.

    Raises
    ------
    InvalidRecordError, RobotLinkError
        A record the 6-D law should not run; a simulated robot that takes version 1 only.
    """

    def __init__(
        self,
        record: PrimitiveRecordV2,
        robot: ZenohRobot,
        state: RobotState,
        *,
        mass_kg: float,
        inertia_kg_m2: float,
        period_s: float,
        options: ControllerOptions,
        rotation_options: RotationOptions | None = None,
    ) -> None:
        check_record_6d(
            record,
            frame_id=state.frame_id,
            mass_kg=mass_kg,
            inertia_kg_m2=inertia_kg_m2,
            period_s=period_s,
            options=options,
        )
        status = robot.status()
        if status is not None:
            versions = status.get("command_versions", [1])
            if not isinstance(versions, list) or 2 not in versions:
                raise RobotLinkError(
                    f"robot {robot.robot} (scene {status.get('scene')}) follows version-1 "
                    "impedance commands only: a 6-D primitive needs one that follows "
                    "ImpedanceCommandV2 (e.g. cprim sim robot --scene peg-chamfer)"
                )
        self.robot = robot
        self.record = record
        self.frame_id = record.frame_id
        assert record.rotation is not None  # check_record_6d refuses it
        self.reference_point_m = record.rotation.reference_point_m
        self.controller = ImpedanceController6D(
            record,
            mass_kg=mass_kg,
            period_s=period_s,
            options=options,
            rotation_options=rotation_options,
        )

    def _at_point(self, state: RobotState) -> PoseState:
        tool = PoseState(
            state.position_m,
            state.orientation_xyzw,
            state.velocity_m_s,
            state.angular_velocity_rad_s,
            state.force_n,
            state.torque_nm,
        )
        return at_reference_point(tool, self.reference_point_m)

    def execute(
        self,
        *,
        execution_id: str = "",
        after_stamp_ns: int = 0,
        start_timeout_s: float = 3.0,
        stop_event: threading.Event | None = None,
    ) -> RemoteExecution6D:
        """Run the record from where the tool is until a stop (module docstring).

        Raises
        ------
        RobotLinkError
            If no state comes within ``start_timeout_s``.
        """
        robot, controller = self.robot, self.controller
        stale_s = controller.options.stale_s
        state = robot.first_state(start_timeout_s, after_stamp_ns=after_stamp_ns)
        point = self._at_point(state)
        start, t0_ns = point.position_m, state.stamp_ns
        controller.start(0.0, point.position_m, point.orientation_xyzw)
        periods = 0
        # A guard against a robot whose clock does not advance (the time limit is by stamps).
        deadline_s = time.monotonic() + 2.0 * controller.execution.time_limit_s + 5.0
        try:
            while controller.stop_reason is None:
                if stop_event is not None and stop_event.is_set():
                    controller.stop(StopReason.INTERRUPTED)
                    break
                if time.monotonic() > deadline_s:
                    controller.stop(StopReason.TIME_LIMIT)
                    break
                new = robot.state.wait_state(stale_s, after_seq=state.seq, since_ns=t0_ns)
                if new is None or robot.state.stale(stale_s):
                    controller.stop(StopReason.STALE_STATE)
                    break
                state, point = new, self._at_point(new)
                if controller.advance((state.stamp_ns - t0_ns) * _NS, point) is None:
                    break
                robot.command_v2(controller.command(state.stamp_ns, self.frame_id, execution_id))
                periods += 1
        finally:
            hold = controller.command(state.stamp_ns, self.frame_id, execution_id, hold=True)
            for _ in range(HOLD_REPEATS):
                robot.command_v2(hold)
        return RemoteExecution6D(
            stop_reason=controller.stop_reason or StopReason.INTERRUPTED,
            start_m=start,
            final_m=point.position_m,
            duration_s=(state.stamp_ns - t0_ns) * _NS,
            peak_force_n=controller.peak_force_n,
            periods=periods,
            held_periods=controller.held_periods,
            final_orientation_xyzw=point.orientation_xyzw,
            stamp_ns=state.stamp_ns,
            peak_torque_nm=controller.peak_torque_nm,
        )

    @staticmethod
    def result(index: int, run: RemoteExecution6D, status: dict[str, Any] | None) -> RunResult:
        """The result of one run, judged on what the robot's ``sim/status`` says."""
        distance = _number(status, "distance_to_goal_m")
        angle = _number(status, "angle_to_goal_deg")
        scene = None if status is None else status.get("scene")
        return RunResult(
            index=index,
            start_m=run.start_m,
            final_m=run.final_m,
            success=judge_6d(
                run.stop_reason, distance, angle, True if status is not None else None
            ),
            distance_to_goal_m=math.nan if distance is None else distance,
            peak_force_n=run.peak_force_n,
            duration_s=run.duration_s,
            stop_reason=run.stop_reason,
            held_periods=run.held_periods,
            scene=None if scene is None else str(scene),
            final_orientation_xyzw=run.final_orientation_xyzw,
            angle_to_goal_deg=math.nan if angle is None else angle,
            peak_torque_nm=run.peak_torque_nm,
        )


__all__ = [
    "DEFAULT_INERTIA_KG_M2",
    "Remote6D",
    "RemoteExecution6D",
    "is_6d",
]
