"""``cprim demo``: teach simple scenes, learn from the recorded files, show the results.

Until the robot cell and the services exist, the demonstrations come from the analytic
Coulomb-friction scenes of ``pipeline.synthetic``. They are written as ROS 2 MCAP and CSV
files and read back through the same readers ``cprim learn`` uses.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from pipeline import analyse
from pipeline.figures import plot_learning
from pipeline.geometry import angle_between_deg
from pipeline.logs import read_demonstration, write_demonstration_csv, write_demonstration_mcap
from pipeline.synthetic.sets import (
    DOWN,
    WALL_PUSH,
    free_space_set,
    funnel_set,
    groove_set,
    wall_slide_set,
)
from schemas import Demonstration
from schemas.arrays import FloatArray


@dataclass(frozen=True)
class Scenario:
    """A demonstration set, the file format it is stored in, and what should be learned."""

    name: str
    describe: str
    make: Callable[[int], list[Demonstration]]
    suffix: str
    truth: FloatArray
    expected_axes: int


SCENARIOS = (
    Scenario(
        "funnel",
        "funnel, 2 perpendicular sides",
        lambda s: funnel_set([0, 90], s),
        ".mcap",
        DOWN,
        2,
    ),
    Scenario(
        "funnel-4", "funnel, 4 sides", lambda s: funnel_set([0, 90, 180, 270], s), ".mcap", DOWN, 2
    ),
    Scenario("groove", "V-groove, both walls", groove_set, ".mcap", DOWN, 1),
    Scenario(
        "free-space", "free space, straight down", lambda s: free_space_set(2, s), ".csv", DOWN, 0
    ),
    Scenario(
        "wall-slide", "along a wall, pressing", lambda s: wall_slide_set(2, s), ".csv", WALL_PUSH, 1
    ),
)


_COLUMNS = ("scene", "input", "direction", "err°", "axes", "margin°", "inliers", "ms")
_LEGEND = (
    "err: angle to the ground truth (straight down; for wall-slide the teacher's push, though "
    "any direction in the feasible set is as good). axes: learned (expected). margin: "
    "Chebyshev radius of Phi. inliers: windows in the consensus. ms: learning time."
)


def _write(demos: list[Demonstration], directory: Path, suffix: str) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for demo in demos:
        path = directory / f"{demo.source}{suffix}"
        if suffix == ".mcap":
            write_demonstration_mcap(path, demo)
        else:
            write_demonstration_csv(path, demo)
        paths.append(path)
    return paths


def _vector(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:+.2f}" for v in values)


def run_demo(out: Path, *, seed: int, console: Console) -> None:
    """Run every scenario into ``out``: files, records, figures, a report and a table."""
    table = Table(title="learned primitives (analytic scenes, mu = 0.25)")
    for column in _COLUMNS:
        left = column in {"scene", "direction"}
        table.add_column(
            column, justify="left" if left else "right", no_wrap=column in {"scene", "direction"}
        )
    rows: list[list[str]] = []
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("teaching and learning", total=len(SCENARIOS))
        for scenario in SCENARIOS:
            progress.update(task, description=f"{scenario.describe}")
            paths = _write(
                scenario.make(seed), out / "demonstrations" / scenario.name, scenario.suffix
            )
            demos = [read_demonstration(path).demonstration for path in paths]
            begin = time.perf_counter()
            result = analyse(demos)
            learn_ms = (time.perf_counter() - begin) * 1e3
            record = result.record
            (out / "records").mkdir(parents=True, exist_ok=True)
            (out / "records" / f"{scenario.name}.json").write_text(record.model_dump_json(indent=2))
            plot_learning(result, out / "figures" / f"{scenario.name}.png", title=scenario.describe)
            error = float(angle_between_deg(np.asarray(record.direction), scenario.truth))
            axes_ok = record.n_compliant_axes == scenario.expected_axes
            evidence = record.evidence
            assert evidence is not None
            row = [
                scenario.name,
                f"{len(paths)}x{scenario.suffix}",
                _vector(record.direction),
                f"{error:.1f}",
                f"{record.n_compliant_axes} ({scenario.expected_axes})",
                f"{np.degrees(evidence.margin_rad):.1f}",
                f"{evidence.n_inliers}/{evidence.n_windows}",
                f"{learn_ms:.0f}",
            ]
            rows.append(row)
            table.add_row(*row, style="" if axes_ok else "red")
            progress.advance(task)
    console.print(table)
    _write_report(out, rows)
    console.print(_LEGEND, style="dim")
    console.print(f"demonstrations, records (JSON), figures (PNG) and report.md in {out}/")


def _write_report(out: Path, rows: list[list[str]]) -> None:
    lines = [
        "# cprim demo",
        "",
        "Demonstrations generated from analytic Coulomb-friction scenes (mu = 0.25), written",
        "as ROS 2 MCAP or CSV, read back and learned with the paper's default parameters.",
        "",
        "| " + " | ".join(_COLUMNS) + " |",
        "|" + "---|" * len(_COLUMNS),
        *("| " + " | ".join(row) + " |" for row in rows),
        "",
        _LEGEND,
        "",
        *(f"![{s.name}](figures/{s.name}.png)" for s in SCENARIOS),
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
