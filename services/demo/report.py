"""What ``cprim demo`` shows: the summary table, the execution figure and ``report.md``.

One :class:`Row` per primitive and scene it was executed on. The terminal table and the
report carry the same rows; the figure draws every run of every row from its start to where
it stopped (top view and side view), with the scene's goal.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich import box
from rich.table import Table

from cprim.schemas.arrays import FloatArray

COLUMNS = (
    "primitive",
    "version",
    "direction",
    "axes",
    "run on",
    "success",
    "median mm",
    "peak N",
    "reports",
)
LEGEND = (
    "axes: learned (expected). success: runs that stopped by the stall or travel rule "
    "within 2 mm of the goal (the funnel's bottom, the groove's line), of the random starts. "
    "median mm: median final distance to the goal. peak N: largest contact force of the runs. "
    "reports: the execution reports the API holds from the row's robot."
)


@dataclass(frozen=True)
class Row:
    """One primitive executed on one scene from several starts.

    Attributes
    ----------
    primitive, version
        The primitive's name and the version that ran.
    direction
        The learned direction, base frame.
    axes, expected_axes
        Compliant axes learned, and what the lesson expects.
    scene
        Where it ran.
    successes
        Per run: whether it succeeded.
    distances_m
        Per run: final distance to the scene's goal, metres.
    peak_force_n
        Largest contact force over the runs, newtons.
    reports
        Execution reports of the version in the API after the runs.
    starts_m, finals_m
        Shape (N, 3): where each run started and stopped, metres.
    goal_m
        Shape (3,): a point of the goal (for the figure), metres.
    """

    primitive: str
    version: int
    direction: tuple[float, float, float]
    axes: int
    expected_axes: int
    scene: str
    successes: tuple[bool, ...]
    distances_m: tuple[float, ...]
    peak_force_n: float
    reports: int
    starts_m: FloatArray = field(repr=False)
    finals_m: FloatArray = field(repr=False)
    goal_m: FloatArray = field(repr=False)

    @property
    def ok(self) -> bool:
        """Every run succeeded and the learned axes are the expected ones."""
        return all(self.successes) and self.axes == self.expected_axes

    def cells(self) -> list[str]:
        """The row's cells, in :data:`COLUMNS` order."""
        finite = [d for d in self.distances_m if math.isfinite(d)]
        median = f"{1e3 * float(np.median(finite)):.2f}" if finite else "-"
        return [
            self.primitive,
            str(self.version),
            " ".join(f"{v:+.2f}" for v in self.direction),
            f"{self.axes} ({self.expected_axes})",
            self.scene,
            f"{sum(self.successes)}/{len(self.successes)}",
            median,
            f"{self.peak_force_n:.1f}",
            str(self.reports),
        ]


def table(rows: Sequence[Row], title: str) -> Table:
    """The summary as a rich table (rows that are not all good in red)."""
    result = Table(title=title, box=box.SIMPLE_HEAD, padding=(0, 1), show_edge=False)
    for column in COLUMNS:
        left = column in {"primitive", "direction", "run on"}
        result.add_column(column, justify="left" if left else "right", no_wrap=True)
    for row in rows:
        result.add_row(*row.cells(), style="" if row.ok else "red")
    return result


def plot_executions(rows: Sequence[Row], path: Path) -> None:
    """Every run from its start (o) to its stop (x), top and side view, one column per row."""
    import matplotlib  # noqa: PLC0415 - heavy, only when drawing

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    figure, axes = plt.subplots(2, len(rows), figsize=(3.6 * len(rows), 6.4), squeeze=False)
    for column, row in enumerate(rows):
        for line, (i, j, name) in enumerate(((0, 1, "y"), (0, 2, "z"))):
            ax = axes[line][column]
            for start, final, good in zip(row.starts_m, row.finals_m, row.successes, strict=True):
                colour = "tab:green" if good else "tab:red"
                ax.plot(
                    1e3 * np.array([start[i], final[i]]),
                    1e3 * np.array([start[j], final[j]]),
                    color=colour,
                    linewidth=0.8,
                )
                ax.plot(1e3 * start[i], 1e3 * start[j], "o", color=colour, markersize=3)
                ax.plot(1e3 * final[i], 1e3 * final[j], "x", color="black", markersize=4)
            ax.plot(1e3 * row.goal_m[i], 1e3 * row.goal_m[j], "*", color="tab:blue", markersize=9)
            ax.set_xlabel("x (mm)")
            ax.set_ylabel(f"{name} (mm)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.3)
            if line == 0:
                ax.set_title(f"{row.primitive} v{row.version} on {row.scene}", fontsize=9)
    figure.suptitle("executions: start (o) to stop (x), goal (*)", fontsize=10)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def write_report(
    out: Path, rows: Sequence[Row], *, intro: Sequence[str], timings: dict[str, float]
) -> Path:
    """Write ``<out>/report.md``: the setup, the table, the timings and the figures."""
    names = sorted({row.primitive for row in rows})
    lines = [
        "# cprim demo",
        "",
        *intro,
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
        *("| " + " | ".join(row.cells()) + " |" for row in rows),
        "",
        LEGEND,
        "",
        "| phase | s |",
        "|---|---|",
        *(f"| {phase} | {seconds:.1f} |" for phase, seconds in timings.items()),
        "",
        "![executions](figures/executions.png)",
        "",
        *(f"![{name}](figures/{name}.png)" for name in names),
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


__all__ = ["COLUMNS", "LEGEND", "Row", "plot_executions", "table", "write_report"]
