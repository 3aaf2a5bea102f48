"""The bodies of ``cprim sim ...`` (imported lazily by :mod:`services.sim.cli`).

Each function takes the parsed options, validates them into the services' models (bad
values become one-line :class:`~services.errors.ServiceError` messages), runs the session
and prints rich tables, or one JSON object.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from rich import box
from rich.console import Console
from rich.table import Table

from schemas.arrays import FloatArray
from services.cli_errors import parse_point
from services.errors import InvalidParameterError, InvalidRecordError
from services.executor.records import load_record
from services.executor.reproduce import SUCCESS_RADIUS_M, reproduce, summarize
from services.sim.params import CellParams, choose_teacher, make_params
from services.sim.scene import GoalKind
from services.sim.scenes import SCENES, build_scene
from services.sim.session import record_demonstrations


def _vector_mm(vector: FloatArray) -> str:
    return ",".join(f"{1e3 * v:.1f}" for v in vector)


def _mm(value: float) -> str:
    return "-" if math.isnan(value) else f"{1e3 * value:.3f}"


def list_scenes(console: Console) -> None:
    """Print the scenes of the cell."""
    table = Table(title="scenes of the robot cell", title_justify="left")
    table.add_column("scene")
    table.add_column("description")
    table.add_column("goal")
    for name in SCENES:
        scene = build_scene(name)
        table.add_row(name, scene.description, str(scene.goal.kind))
    console.print(table)


def run_demonstrate(
    *,
    scene: str,
    out: Path,
    count: int,
    seed: int,
    teacher_name: str,
    cell_values: dict[str, object],
    teacher_values: dict[str, object],
    sensor_values: dict[str, object],
    starts: list[str],
    random_starts: bool,
    direction: str | None,
    robot: str,
    console: Console,
) -> None:
    """``cprim sim demonstrate``: write the demonstrations and print a table of them."""
    cell = make_params(CellParams, cell_values, "cell parameter")
    teacher, sensor = choose_teacher(teacher_name, teacher_values, sensor_values)
    points = [parse_point(text, "--start") for text in starts]
    desired = None if direction is None else parse_point(direction, "--direction")
    written = record_demonstrations(
        scene,
        out,
        count=count,
        seed=seed,
        cell_params=cell,
        teacher=teacher,
        sensor=sensor,
        surface_points_m=points,
        random_starts=random_starts,
        direction=desired,
        robot=robot,
    )
    table = Table(
        title=f"demonstrations of {scene!r} in {out}, seed {seed}",
        title_justify="left",
        box=box.SIMPLE_HEAD,
    )
    table.add_column("file", no_wrap=True)
    table.add_column("start mm", no_wrap=True)
    table.add_column("end")
    for column in ("duration s", "travel mm", "mean force N"):
        table.add_column(column, justify="right")
    for item in written:
        run = item.run
        end = str(run.end)
        if not math.isnan(run.distance_to_goal_m):
            end += f" {1e3 * run.distance_to_goal_m:.1f} mm"
        table.add_row(
            item.path.name,
            _vector_mm(run.start_m),
            end,
            f"{run.duration_s:.2f}",
            f"{1e3 * run.travel_m:.1f}",
            f"{run.mean_force_n:.2f}",
        )
    console.print(table)


def run_reproduce(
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
    """``cprim sim reproduce``: run a record from many starts; print a table or JSON."""
    if axes is not None and axes not in (0, 1, 2):
        raise InvalidParameterError(f"--axes {axes}: must be 0, 1 or 2")
    if starts < 1:
        raise InvalidParameterError(f"--starts {starts}: must be at least 1")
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
            )
        )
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
