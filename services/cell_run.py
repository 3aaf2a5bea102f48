"""A primitive on the simulated robot cell: where the executor and the sim are put together.

The executor (:mod:`services.executor`) runs a record on any backend that implements its
protocols and never imports the simulator; the sim (:mod:`services.sim`) implements them
(:class:`services.sim.backend.MujocoBackend`) and never imports the executor. This module,
outside both packages, is the one place that imports the two to run a record on the cell:

- :func:`reproduce` ``(record, scene, *, starts_m, count, seed, cell_params, options, axes,
  physics_steps_per_period, trace_period_s, stop, on_result) -> list[RunResult]``: the
  cell of a scene (by name or built), the record run from each start with
  :func:`services.executor.run.run_local` and judged by the executor's one success rule.
  The demo, the benchmarks and the tests call it.
- :func:`reproduce_peg` ``(record, scene, *, starts, count, seed, cell_params, options,
  rotation_options, trace_period_s, on_result) -> list[RunResult]``: the same for a
  version-2 (6-D) record on the peg cell of a scene (by name or built, with a robot's hand:
  :func:`services.sim.peg_backend.open_peg_backend`), run from each start with
  :func:`services.executor.run6d.run_local_6d` and judged seated or not
  (:func:`services.executor.results.judge_6d`).
- :func:`sim_reproduce_command`: the body of ``cprim sim reproduce``, a deprecated alias
  of ``cprim execute --record FILE --backend sim --scene NAME`` that keeps its own flags and
  output (a table, or one JSON object) and says on stderr, after its output, what replaces
  it. The root command (:mod:`services.cli`) registers it in the ``sim`` group and hands
  ``cprim execute`` the cell (:func:`services.sim.backend.open_backend`) it needs for
  ``--backend sim``; so neither package's CLI imports the other.

Why here and not in either package: a composition needs both, and either package importing
it would import the other through it (``tests/test_layering.py`` checks the import graph
transitively).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt
from rich import box
from rich.console import Console
from rich.table import Table

from cprim.schemas import PrimitiveRecord
from cprim.schemas.arrays import FloatArray
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.cli_errors import parse_point
from cprim.services.errors import InvalidArgumentError
from cprim.services.executor.backend6d import Pose
from cprim.services.executor.control import ControllerOptions
from cprim.services.executor.errors import InvalidRecordError
from cprim.services.executor.options import RotationOptions
from cprim.services.executor.records import load_record, with_axes
from cprim.services.executor.results import SUCCESS_RADIUS_M, RunResult, summarize
from cprim.services.executor.run import StopSignal, run_local
from cprim.services.executor.run6d import run_local_6d
from cprim.services.sim.backend import open_backend
from cprim.services.sim.params import CellParams, make_params
from cprim.services.sim.peg import PegCellParams
from cprim.services.sim.peg_backend import open_peg_backend
from cprim.services.sim.peg_scenes import PegScene
from cprim.services.sim.scene import GoalKind, Scene
from cprim.services.sim.scenes import build_scene

#: What ``cprim sim reproduce`` says on stderr after its output.
DEPRECATION = (
    "cprim: warning: `cprim sim reproduce` is deprecated and will be removed; use "
    "`cprim execute --record FILE --backend sim --scene NAME` (its --start is a tool centre)"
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
    stop: StopSignal | None = None,
    on_result: Callable[[RunResult], None] | None = None,
) -> list[RunResult]:
    """Run ``record`` on the cell in ``scene`` from each start and judge every run.

    Parameters
    ----------
    record
        The primitive; checked before any motion.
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
    stop, on_result
        As :func:`services.executor.run.run_local`: end the current run and skip the rest
        when triggered; called with each result as it comes.

    Raises
    ------
    UnknownSceneError, StartOffSurfaceError, InvalidRecordError, SimulationError
        On an unknown scene, a start off the surfaces, a record that cannot run here, or
        diverged physics.
    """
    backend = open_backend(scene, cell_params, physics_steps_per_period=physics_steps_per_period)
    if axes is not None:
        record = with_axes(record, axes)
    return run_local(
        record,
        backend,
        starts_m=starts_m,
        count=count,
        seed=seed,
        options=options,
        stop=stop,
        on_result=on_result,
        trace_period_s=trace_period_s,
    )


def reproduce_peg(
    record: PrimitiveRecordV2,
    scene: PegScene | str,
    *,
    starts: list[Pose] | None = None,
    count: int = 20,
    seed: int = 0,
    cell_params: PegCellParams | None = None,
    options: ControllerOptions | None = None,
    rotation_options: RotationOptions | None = None,
    trace_period_s: float | None = None,
    on_result: Callable[[RunResult], None] | None = None,
) -> list[RunResult]:
    """Run ``record`` on the peg cell of ``scene`` from each start and judge every run.

    Parameters
    ----------
    record
        A version-2 record with a rotational part; checked before any motion.
    scene
        A peg scene, or its name in :data:`services.sim.peg_scenes.PEG_SCENES`.
    starts
        Tool-origin poses (the F/T sensor's position and the orientation) above the work,
        placed on it straight below; ``None`` draws ``count`` of the scene's own starts
        with ``seed``.
    cell_params
        The cell (friction, time step); the hand is always the robot's.
    options, rotation_options, trace_period_s, on_result
        As :func:`services.executor.run6d.run_local_6d`.

    Raises
    ------
    UnknownSceneError, InvalidRecordError, SimulationError
        An unknown scene; a record that cannot run here; a start that cannot be placed, or
        diverged physics.
    """
    backend = open_peg_backend(scene, cell_params)
    return run_local_6d(
        record,
        backend,
        starts=starts,
        count=count,
        seed=seed,
        options=options,
        rotation_options=rotation_options,
        on_result=on_result,
        trace_period_s=trace_period_s,
    )


def _vector_mm(vector: FloatArray) -> str:
    return ",".join(f"{1e3 * v:.1f}" for v in vector)


def _mm(value: float) -> str:
    return "-" if math.isnan(value) else f"{1e3 * value:.3f}"


def sim_reproduce_command(
    *,
    record_path: Path,
    scene: str,
    starts: int,
    seed: int,
    axes: int | None,
    chosen: list[str],
    cell_values: dict[str, object],
    as_json: bool,
    console: Console,
) -> None:
    """``cprim sim reproduce`` (deprecated): a record from many starts; a table or JSON.

    ``chosen`` are ``--start`` points on the scene's surfaces (the tool is placed touching
    there). Bad input raises a one-line :class:`~services.errors.ServiceError` before any
    run; the deprecation line follows the output.
    """
    if axes is not None and axes not in (0, 1, 2):
        raise InvalidArgumentError(f"--axes {axes}: must be 0, 1 or 2")
    if starts < 1:
        raise InvalidArgumentError(f"--starts {starts}: must be at least 1")
    cell = make_params(CellParams, cell_values, "cell parameter")
    record = load_record(record_path)
    built = build_scene(scene, cell.tool_radius_m)
    centres = None
    if chosen:
        centres = np.array([built.tool_centre_m(parse_point(t, "--start")) for t in chosen])
    try:
        results = reproduce(
            record, built, starts_m=centres, count=starts, seed=seed, cell_params=cell, axes=axes
        )
    except InvalidRecordError as exc:
        raise InvalidRecordError(f"{record_path}: {exc}") from None
    summary = summarize(results)
    n_axes = record.n_compliant_axes if axes is None else axes
    if as_json:
        print(
            json.dumps(
                {
                    "record": str(record_path),
                    "scene": scene,
                    "n_axes": n_axes,
                    "seed": seed,
                    "success_radius_m": SUCCESS_RADIUS_M,
                    "results": [result.as_dict() for result in results],
                    "summary": summary.as_dict(),
                }
            ),
            flush=True,
        )
        print(DEPRECATION, file=sys.stderr)
        return
    table = Table(
        title=f"{record_path.name} on {scene!r}, {n_axes} compliant axes",
        title_justify="left",
        box=box.SIMPLE_HEAD,
    )
    table.add_column("#", justify="right")
    table.add_column("start mm", no_wrap=True)
    for column in ("success", "distance mm", "peak force N", "time s"):
        table.add_column(column, justify="right", min_width=len(column))
    table.add_column("stop")
    for result in results:
        table.add_row(
            str(result.index),
            _vector_mm(result.start_m),
            "[green]yes[/]" if result.success else "[red]no[/]",
            _mm(result.distance_to_goal_m),
            f"{result.peak_force_n:.2f}",
            f"{result.duration_s:.2f}",
            str(result.stop_reason),
        )
    console.print(table)
    rule = (
        "success: ended by the travel rule"
        if built.goal.kind is GoalKind.NONE
        else f"success: a stall or travel stop within {1e3 * SUCCESS_RADIUS_M:g} mm of the goal"
    )
    console.print(
        f"success {summary.n_success}/{summary.n_starts}, median distance "
        f"{_mm(summary.median_distance_m)} mm, max peak force {summary.max_peak_force_n:.2f} N "
        f"({rule})"
    )
    print(DEPRECATION, file=sys.stderr)


__all__ = ["DEPRECATION", "reproduce", "reproduce_peg", "sim_reproduce_command"]
