"""The executor's Python API: pull a version, run it on a robot or on the cell, report.

What ``cprim execute`` does, for callers in-process (the demo)::

    from cprim.services.executor.run import (
        StopSignal, ZenohRobot, post_reports, pull, reports_of, run_local, run_zenoh,
    )

    pulled = pull("funnel@latest", api_url, token=token, cache_dir=cache_dir)
    with ZenohRobot.connect("sim", connect=["tcp/127.0.0.1:7448"]) as robot:
        results = run_zenoh(pulled.record, robot, count=5, seed=1, scene="funnel-shifted")
    # or, in-process on a cell backend (the MuJoCo cell: services.sim.backend.open_backend)
    results = run_local(pulled.record, backend, count=5, seed=1)
    delivery = post_reports(
        api_url, pulled.name, pulled.version, reports_of(results, "sim"),
        token=token, cache_dir=cache_dir,
    )

- :func:`~services.executor.pull.pull` ``(ref, api_url, *, token, cache_dir, timeout_s,
  warn) -> PulledPrimitive`` (``.record``, ``.name``, ``.version``, ``.source``,
  ``.from_cache``); :func:`~services.executor.pull.load_local` ``(path)`` for a file.
- :func:`run_zenoh` ``(record, robot, *, starts_m, count, seed, scene, options, mass_kg,
  start_timeout_s, stop, on_result) -> list[RunResult]``: on a robot over Zenoh; starts
  by ``sim/reset`` (``starts_m`` chosen tool centres, or ``count`` random ones with
  ``seed``; ``scene`` swaps the workpiece), or once from where the tool is.
- :func:`run_local` ``(record, backend, *, starts_m, count, seed, options, stop,
  on_result, trace_period_s) -> list[RunResult]``: in-process on a
  :class:`~services.executor.backend.CellBackend`; :func:`services.cell_run.reproduce`
  does it on the MuJoCo cell of a scene by name.
- :func:`~services.executor.reports.post_reports` ``(api_url, name, version, reports, *,
  token, cache_dir, timeout_s, warn) -> Delivery``: never raises for the API's sake
  (outbox, ``_rejected``).
- :class:`StopSignal`: ``trigger()`` it (e.g. from a SIGINT handler) to end the current run
  with ``interrupted`` (HOLD on a robot) and skip the remaining starts.

**Success**: :func:`~services.executor.results.judge`, on what the backend knows. A cell
backend, and a simulated robot that reports its distance to the goal (``sim/status``):
a normal stop (stall, travel) within 2 mm of the goal; in a scene without a goal, the
travel rule. On a robot without ``sim/status`` (a real one) the executor cannot see the
goal: a normal stop.
"""

from __future__ import annotations

import math
import threading
import uuid
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from cprim.schemas import PrimitiveRecord
from cprim.schemas.api import ExecutionReport
from cprim.schemas.primitive_v2 import AnyRecord, PrimitiveRecordV2
from cprim.services.executor.backend import CellBackend, execute
from cprim.services.executor.control import ControllerOptions, ImpedanceController, StopReason
from cprim.services.executor.control6d import ImpedanceController6D
from cprim.services.executor.options import RotationOptions
from cprim.services.executor.pull import PulledPrimitive, load_local, pull
from cprim.services.executor.records import check_record, runnable_record
from cprim.services.executor.reports import Delivery, post_reports
from cprim.services.executor.results import RunResult, judge
from cprim.services.executor.zenoh6d import DEFAULT_INERTIA_KG_M2, Remote6D, is_6d
from cprim.services.executor.zenoh_backend import RemoteExecution, ZenohRobot

#: The robot's own controller rate assumed by the record checks (the bus contract: 1 kHz).
ROBOT_PERIOD_S = 0.001
#: Default tool mass for the damping, kilograms (the simulated tool's).
DEFAULT_MASS_KG = 0.5


def reports_of(results: list[RunResult], robot: str) -> list[ExecutionReport]:
    """The execution reports of ``results`` by ``robot``."""
    return [result.report(robot) for result in results]


class StopSignal:
    """Ends the current run and skips the rest when :meth:`trigger` is called.

    Safe to trigger from a signal handler: it sets an event and the running controller's
    stop reason (``interrupted``), nothing that takes a lock.
    """

    def __init__(self) -> None:
        self.event = threading.Event()
        self.controller: ImpedanceController | ImpedanceController6D | None = None

    @property
    def triggered(self) -> bool:
        """Whether :meth:`trigger` was called."""
        return self.event.is_set()

    def trigger(self) -> None:
        """Stop now."""
        self.event.set()
        if self.controller is not None:
            self.controller.stop(StopReason.INTERRUPTED)


def _reset_plans(
    starts_m: npt.ArrayLike | None,
    count: int | None,
    seed: int,
    scene: str | None,
    orientations_xyzw: npt.ArrayLike | None = None,
) -> list[dict[str, Any] | None]:
    if starts_m is not None:
        starts = np.asarray(starts_m, dtype=np.float64).reshape(-1, 3)
        plans: list[dict[str, Any] | None] = [{"start_m": start} for start in starts]
        if orientations_xyzw is not None:
            turns = np.asarray(orientations_xyzw, dtype=np.float64).reshape(len(starts), 4)
            for plan, turn in zip(plans, turns, strict=True):
                assert plan is not None
                plan["orientation_xyzw"] = [float(v) for v in turn]
    elif count is not None or scene is not None:
        total = 1 if count is None else count
        plans = [
            {"random": {"count": total, "seed": seed, "index": index}} for index in range(total)
        ]
    else:
        return [None]
    if scene is not None:
        for plan in plans:
            if plan is not None:
                plan["scene"] = scene
    return plans


def _remote_result(index: int, run: RemoteExecution, status: dict[str, Any] | None) -> RunResult:
    has_goal = None
    distance = None
    scene = None
    if status is not None:
        scene = status.get("scene")
        raw = status.get("distance_to_goal_m")
        distance = float(raw) if isinstance(raw, int | float) else None
        has_goal = distance is not None
    return RunResult(
        index=index,
        start_m=run.start_m,
        final_m=run.final_m,
        success=judge(run.stop_reason, distance, has_goal),
        distance_to_goal_m=math.nan if distance is None else distance,
        peak_force_n=run.peak_force_n,
        duration_s=run.duration_s,
        stop_reason=run.stop_reason,
        held_periods=run.held_periods,
        scene=None if scene is None else str(scene),
        final_orientation_xyzw=run.final_orientation_xyzw,
    )


def run_zenoh(
    record: AnyRecord,
    robot: ZenohRobot,
    *,
    starts_m: npt.ArrayLike | None = None,
    orientations_xyzw: npt.ArrayLike | None = None,
    count: int | None = None,
    seed: int = 0,
    scene: str | None = None,
    options: ControllerOptions | None = None,
    rotation_options: RotationOptions | None = None,
    mass_kg: float = DEFAULT_MASS_KG,
    inertia_kg_m2: float = DEFAULT_INERTIA_KG_M2,
    start_timeout_s: float = 3.0,
    stop: StopSignal | None = None,
    on_result: Callable[[RunResult], None] | None = None,
) -> list[RunResult]:
    """Run ``record`` on a robot over Zenoh, from each start (module docstring).

    Before anything moves: the first state must come within ``start_timeout_s`` and the
    record must pass :func:`~services.executor.records.check_record` for the robot's
    frame, ``mass_kg`` and the robot's 1 kHz controller. A version-2 record with a
    rotational part runs with the 6-D law (:mod:`services.executor.zenoh6d`: checked with
    ``inertia_kg_m2`` too, refused on a simulated robot that follows version 1 only; its
    results carry ``angle_to_goal_deg`` and ``peak_torque_nm``); any other as version 1.

    Parameters
    ----------
    record
        The primitive (validated), version 1 or 2.
    robot
        The connected robot.
    starts_m
        Shape (N, 3): tool centres to reset to (a simulated robot; a peg robot: the tip
        above the work, lowered onto it).
    orientations_xyzw
        Shape (N, 4): the orientations of ``starts_m`` (a peg robot; default upright).
    count, seed
        ``count`` random starts of the robot's scene drawn with ``seed`` (a simulated robot).
    scene
        Swap the simulated robot's workpiece (with the first reset); alone, one random start.
    options
        Executor options (force cap, workspace, stale limit).
    mass_kg
        The tool's mass the damping is computed for, kilograms.
    start_timeout_s
        How long to wait for the robot's state, at the start and after each reset, seconds.
    stop
        Ends the current run and skips the rest when triggered.
    on_result
        Called with each result as it comes (so that a caller keeps them if a later start
        fails).

    Raises
    ------
    RobotLinkError, InvalidRecordError
        No state from the robot, no reset service (a real robot with starts), a refused
        reset; a record this robot should not run.
    """
    options = options or ControllerOptions()
    stop = stop or StopSignal()
    state = robot.first_state(start_timeout_s)
    six_d: Remote6D | None = None
    if is_6d(record):
        assert isinstance(record, PrimitiveRecordV2)
        six_d = Remote6D(
            record,
            robot,
            state,
            mass_kg=mass_kg,
            inertia_kg_m2=inertia_kg_m2,
            period_s=ROBOT_PERIOD_S,
            options=options,
            rotation_options=rotation_options,
        )
        controller = None
    else:
        record3 = runnable_record(record, "the record")
        check_record(
            record3,
            frame_id=state.frame_id,
            mass_kg=mass_kg,
            period_s=ROBOT_PERIOD_S,
            options=options,
        )
        controller = ImpedanceController(
            record3, mass_kg=mass_kg, period_s=ROBOT_PERIOD_S, options=options
        )
    run_id = uuid.uuid4().hex[:12]
    results: list[RunResult] = []
    for index, plan in enumerate(_reset_plans(starts_m, count, seed, scene, orientations_xyzw)):
        if stop.triggered:
            break
        after_ns = 0
        if plan is not None:
            reply = robot.reset(
                start_m=plan.get("start_m"),
                random=plan.get("random"),
                scene=plan.get("scene"),
                orientation_xyzw=plan.get("orientation_xyzw"),
            )
            after_ns = int(reply.get("stamp_ns", 0))
        result = _run_once(
            robot,
            (controller, record.frame_id),
            six_d,
            index=index,
            execution_id=f"{run_id}-{index}",
            after_ns=after_ns,
            start_timeout_s=start_timeout_s,
            stop=stop,
        )
        results.append(result)
        if on_result is not None:
            on_result(result)
    return results


def _run_once(
    robot: ZenohRobot,
    law: tuple[ImpedanceController | None, str],
    six_d: Remote6D | None,
    *,
    index: int,
    execution_id: str,
    after_ns: int,
    start_timeout_s: float,
    stop: StopSignal,
) -> RunResult:
    """One run from where the tool is, with the 3-D controller or the 6-D one, and judged."""
    if six_d is not None:
        stop.controller = six_d.controller
        run6 = six_d.execute(
            execution_id=execution_id,
            after_stamp_ns=after_ns,
            start_timeout_s=start_timeout_s,
            stop_event=stop.event,
        )
        stop.controller = None
        stale = run6.stop_reason is StopReason.STALE_STATE
        return six_d.result(index, run6, None if stale else robot.status())
    controller, frame_id = law
    assert controller is not None
    stop.controller = controller
    run = robot.execute(
        controller,
        frame_id,
        execution_id=execution_id,
        after_stamp_ns=after_ns,
        start_timeout_s=start_timeout_s,
        stop_event=stop.event,
    )
    stop.controller = None
    status = robot.status() if run.stop_reason is not StopReason.STALE_STATE else None
    return _remote_result(index, run, status)


def run_local(
    record: PrimitiveRecord,
    backend: CellBackend,
    *,
    starts_m: npt.ArrayLike | None = None,
    count: int = 1,
    seed: int = 0,
    options: ControllerOptions | None = None,
    stop: StopSignal | None = None,
    on_result: Callable[[RunResult], None] | None = None,
    trace_period_s: float | None = None,
) -> list[RunResult]:
    """Run ``record`` in-process on ``backend`` from each start, and judge every run.

    The record is checked (:func:`~services.executor.records.check_record`) for the
    backend's frame, mass and period, then for each of ``starts_m`` (shape (N, 3), tool
    centres on the workpiece) or of ``count`` random starts drawn with ``seed``: the tool is
    put at rest there, the impedance controller runs until a stop rule fires, the backend
    checks the run, and :func:`~services.executor.results.judge` judges where it stopped.

    Parameters
    ----------
    trace_period_s
        Keep a trace of every run sampled at this period, seconds (``None``: none).

    Raises
    ------
    InvalidRecordError, StartOffSurfaceError, SimulationError
        Before any motion, except the last (e.g. diverged physics).
    """
    check_record(
        record,
        frame_id=backend.frame_id,
        mass_kg=backend.mass_kg,
        period_s=backend.period_s,
        options=options,
    )
    controller = ImpedanceController(
        record, mass_kg=backend.mass_kg, period_s=backend.period_s, options=options
    )
    stop = stop or StopSignal()
    results: list[RunResult] = []
    for index, start in enumerate(backend.starts_m(starts_m, count=count, seed=seed)):
        if stop.triggered:
            break
        stop.controller = controller
        backend.reset(start)
        run = execute(backend, controller, trace_period_s=trace_period_s)
        stop.controller = None
        backend.check()
        distance = backend.distance_to_goal_m(run.final_m)
        result = RunResult(
            index=index,
            start_m=run.start_m,
            final_m=run.final_m,
            success=judge(run.stop_reason, distance, backend.has_goal),
            distance_to_goal_m=distance,
            peak_force_n=run.peak_force_n,
            duration_s=run.duration_s,
            stop_reason=run.stop_reason,
            held_periods=run.held_periods,
            scene=backend.scene,
            trace=run.trace,
        )
        results.append(result)
        if on_result is not None:
            on_result(result)
    return results


__all__ = [
    "DEFAULT_MASS_KG",
    "ROBOT_PERIOD_S",
    "Delivery",
    "PulledPrimitive",
    "RunResult",
    "StopSignal",
    "ZenohRobot",
    "judge",
    "load_local",
    "post_reports",
    "pull",
    "reports_of",
    "run_local",
    "run_zenoh",
]
