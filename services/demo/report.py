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
    "axes: learned (expected), + the rotational compliant axes of a 6-D primitive. success: "
    "runs that stopped by the stall or travel rule within 2 mm of the goal (the funnel's "
    "bottom, the groove's line), or for the peg seated within 1 mm and 1 degree, of the random "
    "starts. median mm: median final distance to the goal (the peg's tip; / the median angle "
    "to a seated orientation). peak N: largest contact force of the runs. "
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
    goal_direction
        Shape (3,): the goal line's unit direction (the groove's rest line), base frame;
        zeros for a point goal (the funnel's rest point), as ``services.sim.scene.Goal``.
    angles_deg
        Per run of a 6-D primitive: the angle to a seated orientation at the stop, degrees
        (empty for a 3-D primitive).
    rotational_axes
        A 6-D primitive's rotational compliant axes (``None``: a 3-D primitive).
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
    goal_direction: FloatArray = field(default_factory=lambda: np.zeros(3), repr=False)
    angles_deg: tuple[float, ...] = ()
    rotational_axes: int | None = None

    @property
    def ok(self) -> bool:
        """Every run succeeded and the learned axes are the expected ones."""
        return all(self.successes) and self.axes == self.expected_axes

    def cells(self) -> list[str]:
        """The row's cells, in :data:`COLUMNS` order."""
        finite = [d for d in self.distances_m if math.isfinite(d)]
        median = f"{1e3 * float(np.median(finite)):.2f}" if finite else "-"
        angles = [a for a in self.angles_deg if math.isfinite(a)]
        if angles:
            median += f" / {float(np.median(angles)):.1f} deg"
        axes = f"{self.axes} ({self.expected_axes})"
        if self.rotational_axes is not None:
            axes += f" + {self.rotational_axes} rot"
        return [
            self.primitive,
            str(self.version),
            " ".join(f"{v:+.2f}" for v in self.direction),
            axes,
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
    """Every run from its start to its stop, top and side view, one column per row (PNG).

    Drawn by :func:`services.demo.executions_figure.executions_figure`; ``path``'s parents
    are created.
    """
    from cprim.services.demo.executions_figure import executions_figure  # noqa: PLC0415 - heavy

    figure = executions_figure(rows)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)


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


__all__ = [
    "COLUMNS",
    "LEGEND",
    "Row",
    "plot_executions",
    "table",
    "write_report",
]
