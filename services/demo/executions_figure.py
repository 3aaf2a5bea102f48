"""The execution figure of ``cprim demo``: every run from its start to its stop.

One column per :class:`services.demo.report.Row` (a primitive on a scene), a top view (x-y)
and a side view (x-z). Paths and stops are coloured by success, with a key; the stops are
drawn over the goal (zorder), so a run that stopped on it stays visible; a point goal (the
funnel's rest point) is a star, a line goal (the groove's rest line) a dashed line. Drawn on
an Agg canvas of its own: no ``pyplot`` state.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from cprim.schemas.arrays import FloatArray
from cprim.services.demo.report import Row

#: How the execution figure draws a stop: (marker, colour, legend text) by success.
_STOPS = {
    True: ("x", "tab:green", "stop, succeeded"),
    False: ("D", "tab:red", "stop, failed"),
}
#: Drawing order: paths under starts under the goal under the stops (so none hides a stop).
_Z_PATH, _Z_START, _Z_GOAL, _Z_STOP = 2.0, 3.0, 4.0, 5.0


def _goal_direction(row: Row, i: int, j: int) -> FloatArray | None:
    """The goal line's direction in the view's plane (i, j), ``None`` for a point there."""
    if not np.any(row.goal_direction):
        return None
    direction = np.array([row.goal_direction[i], row.goal_direction[j]], dtype=np.float64)
    return direction if float(np.hypot(*direction)) > 1e-6 else None


def _draw_goal(ax: Axes, row: Row, i: int, j: int) -> str:
    """The goal in view (i, j): a star for a point, a dashed line for a line; its key."""
    point = 1e3 * np.array([row.goal_m[i], row.goal_m[j]])
    direction = _goal_direction(row, i, j)
    if direction is None:
        ax.plot(*point, "*", color="tab:blue", ms=13, alpha=0.6, zorder=_Z_GOAL, label="goal")
        return "goal (point)"
    ax.axline(
        tuple(point),
        tuple(point + direction),
        color="tab:blue",
        ls="--",
        lw=1.4,
        zorder=_Z_GOAL,
        label="goal",
    )
    return "goal (line)"


def _draw_view(ax: Axes, row: Row, i: int, j: int) -> str:
    """One view of one row's runs; the kind of goal it drew."""
    for start, final, good in zip(row.starts_m, row.finals_m, row.successes, strict=True):
        marker, colour, _text = _STOPS[good]
        xs, ys = 1e3 * np.array([start[i], final[i]]), 1e3 * np.array([start[j], final[j]])
        ax.plot(xs, ys, color=colour, lw=0.8, alpha=0.7, zorder=_Z_PATH)
        ax.plot(xs[0], ys[0], "o", mfc="white", mec="0.3", ms=4, zorder=_Z_START)
        ax.plot(
            xs[1],
            ys[1],
            marker,
            color=colour,
            mec=colour,
            mfc="none",
            ms=6,
            mew=1.6,
            zorder=_Z_STOP,
            label=_STOPS[good][2],
        )
    return _draw_goal(ax, row, i, j)


def _key(goals: set[str], outcomes: set[bool]) -> list[Line2D]:
    """The figure's key: starts, the stops by success, and each kind of goal drawn."""
    handles = [Line2D([], [], ls="none", marker="o", mfc="white", mec="0.3", ms=5, label="start")]
    for good in (True, False):
        if good in outcomes:
            marker, colour, text = _STOPS[good]
            handles.append(
                Line2D(
                    [],
                    [],
                    color=colour,
                    lw=0.8,
                    marker=marker,
                    mfc="none",
                    mec=colour,
                    ms=7,
                    mew=1.6,
                    label=f"path and {text}",
                )
            )
    if "goal (point)" in goals:
        star = Line2D([], [], ls="none", marker="*", color="tab:blue", ms=13, alpha=0.6)
        handles.append(star)
        star.set_label("goal: the funnel's rest point")
    if "goal (line)" in goals:
        handles.append(
            Line2D([], [], color="tab:blue", ls="--", lw=1.4, label="goal: the groove's rest line")
        )
    return handles


def executions_figure(rows: Sequence[Row]) -> Figure:
    """The figure of ``rows`` (module docstring).

    Parameters
    ----------
    rows
        The demo's rows: runs, successes and goal of each primitive on each scene.

    Returns
    -------
    matplotlib.figure.Figure
        Two rows of axes per row of ``rows``, labelled ``<primitive>/<scene>/top`` and
        ``.../side`` (``Axes.get_label``), and a figure legend: the key.
    """
    figure = Figure(figsize=(3.8 * max(len(rows), 1), 7.2), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, max(len(rows), 1), squeeze=False)
    goals: set[str] = set()
    for column, row in enumerate(rows):
        for line, (i, j, name) in enumerate(((0, 1, "y"), (0, 2, "z"))):
            ax = axes[line][column]
            goals.add(_draw_view(ax, row, i, j))
            ax.set_xlabel("x (mm)")
            ax.set_ylabel(f"{name} (mm)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.3)
            ax.set_label(f"{row.primitive}/{row.scene}/{'top' if line == 0 else 'side'}")
        good = sum(row.successes)
        axes[0][column].set_title(
            f"{row.primitive} v{row.version} on {row.scene}\n"
            f"{good} of {len(row.successes)} succeeded",
            fontsize=9,
        )
    outcomes = {good for row in rows for good in row.successes}
    figure.legend(handles=_key(goals, outcomes), loc="outside lower center", ncols=3, fontsize=8)
    figure.suptitle("executions: top view (x-y) and side view (x-z)", fontsize=10)
    return figure


__all__ = ["executions_figure"]
