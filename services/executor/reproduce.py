"""Reproduce a primitive on the simulated robot cell from many starts, and judge each run.

:func:`reproduce` builds the cell for a scene once, then for every start puts the tool at
rest there, runs the impedance controller through the MuJoCo backend until a stop rule
fires, and reports a :class:`RunResult`; :func:`summarize` condenses them.

**Success.** In a scene with a goal (funnels, grooves) a run succeeds when it ended by a
normal stop rule (stall or travel, not the force or time limit) with the tool's centre
within :data:`SUCCESS_RADIUS_M` = 2 mm of the goal: the rest point at the funnel's bottom,
or the rest line along the groove's bottom (rigid-contact positions: at the executor's
10 N the soft contact sinks the tool about 0.15 mm deeper in a funnel, 0.7 mm in the
groove). In a scene without a goal (free space, a wall) a run succeeds
when it ended by the travel rule: it went the primitive's whole way without stalling or
hitting a limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from schemas import PrimitiveRecord
from schemas.api import ExecutionReport
from schemas.arrays import FloatArray
from services.executor.backend import Execution, Trace
from services.executor.control import ControllerOptions, ImpedanceController, StopReason
from services.executor.mujoco_backend import MujocoBackend, run_on_cell
from services.executor.records import check_record, with_axes
from services.sim.cell import Cell
from services.sim.params import CellParams
from services.sim.scene import GoalKind, Scene
from services.sim.scenes import build_scene

#: A run in a scene with a goal succeeds within this distance of it, metres.
SUCCESS_RADIUS_M = 0.002
#: Stop rules that end a motion normally.
NORMAL_STOPS = (StopReason.STALL, StopReason.TRAVEL)


@dataclass(frozen=True)
class RunResult:
    """One run of a primitive from one start (on the cell, or on a robot over Zenoh).

    Attributes
    ----------
    index
        Position of the start in the list.
    start_m, final_m
        Shape (3,): tool centre at the start and at the stop, metres, base frame.
    success
        See the module docstring.
    distance_to_goal_m
        Final distance of the tool centre to the scene's goal, metres (``nan``: no goal,
        or not known).
    peak_force_n
        Largest measured contact force, newtons.
    duration_s
        Time until the stop, seconds (simulated time, or the robot's stamps).
    stop_reason
        The stop rule that ended the run.
    held_periods
        Control periods in which the set-point waited at its force cap.
    scene
        The scene, if known.
    final_orientation_xyzw
        Shape (4,): the tool's orientation at the stop, if the backend measures it.
    trace
        The sampled motion, if asked for.
    """

    index: int
    start_m: FloatArray
    final_m: FloatArray
    success: bool
    distance_to_goal_m: float
    peak_force_n: float
    duration_s: float
    stop_reason: StopReason
    held_periods: int
    scene: str | None = None
    final_orientation_xyzw: FloatArray | None = None
    trace: Trace | None = None

    def report(self, robot: str) -> ExecutionReport:
        """The execution report of this run by ``robot`` (``POST .../executions``)."""
        x, y, z = (float(v) for v in self.final_m)
        orientation = self.final_orientation_xyzw
        return ExecutionReport(
            success=self.success,
            final_position_m=(x, y, z),
            final_orientation_xyzw=None
            if orientation is None
            else (
                float(orientation[0]),
                float(orientation[1]),
                float(orientation[2]),
                float(orientation[3]),
            ),
            peak_force_n=self.peak_force_n,
            duration_s=max(0.0, self.duration_s),
            stop_reason=str(self.stop_reason),
            robot=robot,
        )

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (no trace; ``null`` for an unknown distance or orientation)."""
        distance = None if math.isnan(self.distance_to_goal_m) else self.distance_to_goal_m
        orientation = self.final_orientation_xyzw
        return {
            "index": self.index,
            "scene": self.scene,
            "start_m": self.start_m.tolist(),
            "final_m": self.final_m.tolist(),
            "final_orientation_xyzw": None if orientation is None else orientation.tolist(),
            "success": self.success,
            "distance_to_goal_m": distance,
            "peak_force_n": self.peak_force_n,
            "duration_s": self.duration_s,
            "stop_reason": str(self.stop_reason),
            "held_periods": self.held_periods,
        }


@dataclass(frozen=True)
class ReproductionSummary:
    """The results of many starts in one line.

    Attributes
    ----------
    n_starts, n_success
        Runs, and successful runs.
    median_distance_m
        Median final distance to the goal, metres (``nan`` without a goal).
    max_peak_force_n
        Largest peak contact force over the runs, newtons.
    """

    n_starts: int
    n_success: int
    median_distance_m: float
    max_peak_force_n: float

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        median = None if math.isnan(self.median_distance_m) else self.median_distance_m
        return {
            "n_starts": self.n_starts,
            "n_success": self.n_success,
            "median_distance_m": median,
            "max_peak_force_n": self.max_peak_force_n,
        }


def is_success(scene: Scene, stop_reason: StopReason, distance_to_goal_m: float) -> bool:
    """Whether a run that ended so is a success in ``scene`` (module docstring)."""
    if scene.goal.kind is GoalKind.NONE:
        return stop_reason is StopReason.TRAVEL
    return stop_reason in NORMAL_STOPS and distance_to_goal_m <= SUCCESS_RADIUS_M


def summarize(results: list[RunResult]) -> ReproductionSummary:
    """Success count, median final distance and the largest peak force of ``results``."""
    distances = [r.distance_to_goal_m for r in results if not math.isnan(r.distance_to_goal_m)]
    return ReproductionSummary(
        n_starts=len(results),
        n_success=sum(r.success for r in results),
        median_distance_m=float(np.median(distances)) if distances else math.nan,
        max_peak_force_n=max((r.peak_force_n for r in results), default=0.0),
    )


def reproduce(
    record: PrimitiveRecord,
    scene: Scene | str,
    *,
    starts_m: npt.ArrayLike | None = None,
    count: int = 20,
    seed: int = 0,
    cell_params: CellParams | None = None,
    options: ControllerOptions | None = None,
    axes: int | None = None,
    physics_steps_per_period: int = 1,
    trace_period_s: float | None = None,
) -> list[RunResult]:
    """Run ``record`` on the cell in ``scene`` from each start and judge every run.

    Parameters
    ----------
    record
        The primitive; checked with :func:`~services.executor.records.check_record` before
        any motion.
    scene
        A scene, or its name in :data:`services.sim.scenes.SCENES` (built for the cell's
        tool radius).
    starts_m
        Shape (N, 3): tool centres touching the scene (e.g. from
        :meth:`Scene.tool_centre_m` or :meth:`Scene.random_starts_m`); ``None`` draws
        ``count`` random starts with ``seed``.
    count, seed
        Number of random starts and their seed (used only when ``starts_m`` is ``None``).
    cell_params
        The cell (friction, time step, tool); defaults if ``None``.
    options
        Executor options.
    axes
        Override the number of compliant axes (0, 1 or 2; see
        :func:`~services.executor.records.with_axes`); ``None`` keeps the record's.
    physics_steps_per_period
        Physics steps per control period of the MuJoCo backend.
    trace_period_s
        Keep a trace of every run sampled at this period, seconds.

    Raises
    ------
    UnknownSceneError, StartOffSurfaceError, InvalidRecordError, SimulationError
        On an unknown scene, a start off the surfaces, a record that cannot run here, or
        diverged physics.
    """
    session = CellSession(
        record,
        scene,
        cell_params=cell_params,
        options=options,
        axes=axes,
        physics_steps_per_period=physics_steps_per_period,
    )
    starts = session.starts(starts_m, count=count, seed=seed)
    return [
        session.run(index, start, trace_period_s=trace_period_s)
        for index, start in enumerate(starts)
    ]


class CellSession:
    """The cell of one scene, ready to run one record from start after start.

    What :func:`reproduce` does, one run at a time: the record is checked and the cell,
    backend and controller are built once, in the constructor (same parameters as
    :func:`reproduce`); :attr:`controller` is exposed so that a caller can stop a run from
    outside (:meth:`~services.executor.control.ImpedanceController.stop`, e.g. on SIGINT).

    Raises
    ------
    UnknownSceneError, InvalidRecordError
        On an unknown scene or a record that cannot run here (before any motion).
    """

    def __init__(
        self,
        record: PrimitiveRecord,
        scene: Scene | str,
        *,
        cell_params: CellParams | None = None,
        options: ControllerOptions | None = None,
        axes: int | None = None,
        physics_steps_per_period: int = 1,
    ) -> None:
        params = cell_params or CellParams()
        if isinstance(scene, str):
            scene = build_scene(scene, params.tool_radius_m)
        if axes is not None:
            record = with_axes(record, axes)
        self.scene = scene
        self.backend = MujocoBackend(
            Cell(scene, params), physics_steps_per_period=physics_steps_per_period
        )
        check_record(
            record,
            frame_id=params.frame_id,
            mass_kg=self.backend.mass_kg,
            period_s=self.backend.period_s,
            options=options,
        )
        self.controller = ImpedanceController(
            record, mass_kg=self.backend.mass_kg, period_s=self.backend.period_s, options=options
        )

    def starts(
        self, starts_m: npt.ArrayLike | None = None, *, count: int = 20, seed: int = 0
    ) -> FloatArray:
        """The checked starts ``starts_m``, or ``count`` random ones drawn with ``seed``.

        Raises
        ------
        StartOffSurfaceError
            If a given start is not on the scene's surfaces.
        """
        if starts_m is None:
            return self.scene.random_starts_m(count, np.random.default_rng(seed))
        starts = np.asarray(starts_m, dtype=np.float64).reshape(-1, 3)
        return np.array([self.scene.check_tool_centre(start) for start in starts]).reshape(-1, 3)

    def run(
        self, index: int, start_m: npt.ArrayLike, *, trace_period_s: float | None = None
    ) -> RunResult:
        """Put the tool at rest at ``start_m``, run until a stop rule fires, judge the run.

        Raises
        ------
        SimulationError
            If the physics diverged.
        """
        run = run_on_cell(self.backend, self.controller, start_m, trace_period_s=trace_period_s)
        return _judge(self.scene, index, run)


def _judge(scene: Scene, index: int, run: Execution) -> RunResult:
    distance = scene.goal.distance_m(run.final_m)
    return RunResult(
        index=index,
        start_m=run.start_m,
        final_m=run.final_m,
        success=is_success(scene, run.stop_reason, distance),
        distance_to_goal_m=distance,
        peak_force_n=run.peak_force_n,
        duration_s=run.duration_s,
        stop_reason=run.stop_reason,
        held_periods=run.held_periods,
        scene=scene.name,
        trace=run.trace,
    )
