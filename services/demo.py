"""``cprim demo``: teach the robot cell, learn from the recorded files, run what was learned.

The simulated teacher demonstrates in the MuJoCo cell (2 perpendicular funnel sides, both
groove walls, straight down in free space); each demonstration is written as a ROS 2 MCAP
file and read back through the readers ``cprim learn`` uses; each primitive is learned and
then executed by the impedance executor from random starts on changed workpieces (the
funnel shifted and tilted, the groove) to show that the geometry does the aligning.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich import box
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from pipeline import analyse
from pipeline.figures import plot_learning
from pipeline.logs import read_demonstration
from services.executor.reproduce import reproduce, summarize
from services.sim.session import record_demonstrations


@dataclass(frozen=True)
class Lesson:
    """What the teacher shows, where the learned primitive is then run, what to expect."""

    name: str
    taught_on: str
    run_on: tuple[str, ...]
    expected_axes: int


LESSONS = (
    Lesson("funnel", "funnel", ("funnel-shifted", "funnel-tilted"), 2),
    Lesson("groove", "groove", ("groove",), 1),
    Lesson("free", "free", ("free",), 0),
)
_COLUMNS = ("primitive", "direction", "axes", "margin°", "run on", "ok", "mm", "peak N")
_TERMINAL_COLUMNS = ("primitive", "direction", "axes", "run on", "ok", "mm", "peak N")


def _vector(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:+.2f}" for v in values)


def run_demo(out: Path, *, seed: int, starts: int, console: Console) -> None:
    """Teach, learn and execute every lesson into ``out``; print a table, write a report."""
    began = time.perf_counter()
    table = Table(
        title=f"taught in the MuJoCo cell, learned, executed from {starts} starts",
        box=box.SIMPLE_HEAD,
        padding=(0, 1),
        show_edge=False,
    )
    for column in _TERMINAL_COLUMNS:
        left = column in {"primitive", "direction", "run on"}
        table.add_column(column, justify="left" if left else "right", no_wrap=True)
    rows: list[list[str]] = []
    steps = sum(1 + len(lesson.run_on) for lesson in LESSONS)
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("teaching", total=steps)
        for lesson in LESSONS:
            progress.update(task, description=f"teaching {lesson.name}")
            written = record_demonstrations(
                lesson.taught_on, out / "demonstrations" / lesson.name, count=2, seed=seed
            )
            demos = [read_demonstration(item.path).demonstration for item in written]
            result = analyse(demos)
            record = result.record
            (out / "records").mkdir(parents=True, exist_ok=True)
            (out / "records" / f"{lesson.name}.json").write_text(record.model_dump_json(indent=2))
            plot_learning(result, out / "figures" / f"{lesson.name}.png", title=lesson.name)
            progress.advance(task)
            evidence = record.evidence
            margin = f"{np.degrees(evidence.margin_rad):.1f}" if evidence else "-"
            for scene in lesson.run_on:
                progress.update(task, description=f"running {lesson.name} on {scene}")
                summary = summarize(reproduce(record, scene, count=starts, seed=seed))
                distance = summary.median_distance_m
                row = [
                    lesson.name,
                    _vector(record.direction),
                    f"{record.n_compliant_axes} ({lesson.expected_axes})",
                    margin,
                    scene,
                    f"{summary.n_success}/{summary.n_starts}",
                    "-" if np.isnan(distance) else f"{distance * 1e3:.2f}",
                    f"{summary.max_peak_force_n:.1f}",
                ]
                rows.append(row)
                ok = record.n_compliant_axes == lesson.expected_axes
                shown = [row[_COLUMNS.index(column)] for column in _TERMINAL_COLUMNS]
                table.add_row(*shown, style="" if ok and summary.n_success == starts else "red")
                progress.advance(task)
    console.print(table)
    console.print(_LEGEND, style="dim")
    elapsed = time.perf_counter() - began
    _write_report(out, rows, elapsed)
    console.print(
        f"{elapsed:.0f} s; demonstrations (MCAP), records (JSON), figures (PNG) and "
        f"report.md in {out}/"
    )


_LEGEND = (
    "axes: learned (expected). margin: Chebyshev radius of Phi (in the report). ok: runs "
    "that stopped within 2 mm of the goal (the funnel's bottom, the groove's line; in free "
    "space: the learned travel reached). mm: median final distance to the goal. peak: "
    "largest contact force."
)


def _write_report(out: Path, rows: list[list[str]], elapsed_s: float) -> None:
    lines = [
        "# cprim demo",
        "",
        "The simulated teacher demonstrated twice per lesson in the MuJoCo cell (mu = 0.25);",
        "the files were read back, learned with the paper's default parameters, and each",
        "primitive was executed by the impedance executor from random starts.",
        "",
        "| " + " | ".join(_COLUMNS) + " |",
        "|" + "---|" * len(_COLUMNS),
        *("| " + " | ".join(row) + " |" for row in rows),
        "",
        _LEGEND,
        "",
        f"Wall time: {elapsed_s:.0f} s.",
        "",
        *(f"![{lesson.name}](figures/{lesson.name}.png)" for lesson in LESSONS),
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
