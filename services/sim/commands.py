"""The bodies of ``cprim sim scenes`` and ``cprim sim demonstrate`` (imported lazily).

Each function takes the parsed options, validates them into the services' models (bad
values become one-line :class:`~services.errors.ServiceError` messages), runs the session
and prints rich tables. ``cprim sim reproduce`` runs the executor on the cell, so its body
is outside this package (:mod:`services.cell_run`).
"""

from __future__ import annotations

import math
from pathlib import Path

from rich import box
from rich.console import Console
from rich.table import Table

from cprim.schemas.arrays import FloatArray
from cprim.services.cli_errors import parse_point
from cprim.services.sim.params import CellParams, choose_teacher, make_params
from cprim.services.sim.peg_scenes import PEG_SCENES
from cprim.services.sim.scenes import SCENES, build_scene
from cprim.services.sim.session import record_demonstrations


def _vector_mm(vector: FloatArray) -> str:
    return ",".join(f"{1e3 * v:.1f}" for v in vector)


def list_scenes(console: Console) -> None:
    """Print the scenes of the cell."""
    table = Table(title="scenes of the robot cell", title_justify="left")
    table.add_column("scene")
    table.add_column("description")
    table.add_column("goal")
    for name in SCENES:
        scene = build_scene(name)
        table.add_row(name, scene.description, str(scene.goal.kind))
    for name, builder in PEG_SCENES.items():
        peg = builder()
        goal = "seated" if peg.goal_tip_m is not None else "aligned"
        table.add_row(name, peg.description, goal)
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
