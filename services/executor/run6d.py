"""Run a version-2 (6-D) primitive in-process on a cell backend, from many starts.

The 6-D counterpart of :func:`services.executor.run.run_local`::

    from cprim.services.executor.run6d import run_local_6d

    results = run_local_6d(record_v2, backend, count=50, seed=1)

with ``backend`` a :class:`~services.executor.backend6d.CellBackend6D` (the MuJoCo peg
cell: :func:`services.sim.peg_backend.open_peg_backend`; by scene name,
:func:`services.cell_run.reproduce_peg`). The record is checked before any motion
(:func:`~services.executor.records.check_record_6d`, for the backend's frame, mass,
rotational inertia and period); then, from each start, the tool is put at rest there, the
:class:`~services.executor.control6d.ImpedanceController6D` runs about the record's
reference point until a stop rule fires (:func:`~services.executor.backend6d.execute_6d`),
the backend checks the run, and :func:`~services.executor.results.judge_6d` judges it:
seated within 1 mm and 1 degree of the goal after a normal stop.

A record without a rotational part is refused here (it runs with the 3-D law,
:func:`services.executor.run.run_local`).
"""

from __future__ import annotations

from collections.abc import Callable

from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.executor.backend6d import (
    CellBackend6D,
    Controller6D,
    Execution6D,
    Pose,
    execute_6d,
)
from cprim.services.executor.control6d import ImpedanceController6D
from cprim.services.executor.options import ControllerOptions, RotationOptions
from cprim.services.executor.records import check_record_6d
from cprim.services.executor.results import RunResult, judge_6d


def result_of(index: int, run: Execution6D, backend: CellBackend6D) -> RunResult:
    """The judged :class:`RunResult` of one 6-D run on ``backend`` (its goal and scene)."""
    distance = backend.distance_to_goal_m(run.final_m, run.final_xyzw)
    angle = backend.angle_to_goal_deg(run.final_xyzw)
    return RunResult(
        index=index,
        start_m=run.start_m,
        final_m=run.final_m,
        success=judge_6d(run.stop_reason, distance, angle, backend.has_goal),
        distance_to_goal_m=distance,
        peak_force_n=run.peak_force_n,
        duration_s=run.duration_s,
        stop_reason=run.stop_reason,
        held_periods=run.held_periods,
        scene=backend.scene,
        final_orientation_xyzw=run.final_xyzw,
        trace=run.trace,
        angle_to_goal_deg=angle,
        peak_torque_nm=run.peak_torque_nm,
    )


def run_controller_6d(
    controller: Controller6D,
    backend: CellBackend6D,
    starts: list[Pose],
    *,
    on_result: Callable[[RunResult], None] | None = None,
    trace_period_s: float | None = None,
) -> list[RunResult]:
    """Run one 6-D controller (a primitive's, or a baseline's) from each start, judged.

    The controller is restarted at each start (:meth:`Controller6D.start`).
    """
    results: list[RunResult] = []
    for index, (position, orientation) in enumerate(starts):
        backend.reset(position, orientation)
        run = execute_6d(backend, controller, trace_period_s=trace_period_s)
        backend.check()
        result = result_of(index, run, backend)
        results.append(result)
        if on_result is not None:
            on_result(result)
    return results


def run_local_6d(
    record: PrimitiveRecordV2,
    backend: CellBackend6D,
    *,
    starts: list[Pose] | None = None,
    count: int = 1,
    seed: int = 0,
    options: ControllerOptions | None = None,
    rotation_options: RotationOptions | None = None,
    on_result: Callable[[RunResult], None] | None = None,
    trace_period_s: float | None = None,
) -> list[RunResult]:
    """Run ``record`` in-process on ``backend`` from each start, and judge every run.

    Parameters
    ----------
    record
        A version-2 record with a rotational part.
    backend
        The cell.
    starts
        Tool-origin poses (position (3,), orientation (4,)) the backend places on its
        work (:meth:`CellBackend6D.starts`); ``None`` draws ``count`` with ``seed``.
    count, seed
        Random starts, used only when ``starts`` is ``None``.
    options, rotation_options
        The executor's choices (caps, limits, workspace; the torque cap, the held stall).
    on_result
        Called with each result as it comes.
    trace_period_s
        Keep a :class:`~services.executor.backend6d.Trace6D` of every run at this period.

    Raises
    ------
    InvalidRecordError
        Before any motion: a record this backend should not run (no rotational part,
        another frame, gains the loop cannot integrate).
    ServiceError
        A subclass from the backend: a start it cannot place, diverged physics.
    """
    check_record_6d(
        record,
        frame_id=backend.frame_id,
        mass_kg=backend.mass_kg,
        inertia_kg_m2=backend.inertia_kg_m2,
        period_s=backend.period_s,
        options=options,
    )
    controller = ImpedanceController6D(
        record,
        mass_kg=backend.mass_kg,
        period_s=backend.period_s,
        options=options,
        rotation_options=rotation_options,
    )
    placed = backend.starts(starts, count=count, seed=seed)
    return run_controller_6d(
        controller, backend, placed, on_result=on_result, trace_period_s=trace_period_s
    )


__all__ = ["result_of", "run_controller_6d", "run_local_6d"]
