"""The figures of E4: trajectories like Fig. 12, and where every run ended.

``e4_fig12_trajectories.png``: one column per scene. Top row, a vertical section through
the goal (x-z for the funnels, y-z for the groove) with the scene's surface and the tool
centre's path from two starts, one on each side, for the learned primitive, the stiff
controller and the DMP. Bottom row, the top view: every random start (over the whole
workpiece), where each controller ended, the goal and the DMP's learned goal.

``e4_final_distance.png``: every run's final distance to the goal per scene and controller,
and beside it the success rate per start-distance band of every scene and controller.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from bench.paper.dmp import DmpBaseline
from bench.paper.e4_reproduce import GOAL_SUCCESS
from bench.paper.e4_runs import SCENES, E4Data, controllers
from bench.paper.e4_workpiece import band_counts, bands_m
from cprim.schemas.arrays import FloatArray
from cprim.services.sim.scene import Scene
from cprim.services.sim.scenes import build_scene

#: Style per controller label prefix: colour, line style, end marker.
_STYLE = {
    "2-axis": ("tab:blue", "-", "o"),
    "groove": ("tab:green", "-", "s"),
    "stiff": ("tab:orange", ":", "^"),
    "DMP (1 funnel": ("tab:red", "--", "x"),
    "DMP (1 groove": ("tab:purple", "--", "+"),
    "5 deg off": ("tab:cyan", "-.", "d"),
}
_TINY = {
    "2-axis": "2-axis",
    "groove": "1-axis",
    "stiff": "stiff",
    "DMP (1 funnel": "DMP-f",
    "DMP (1 groove": "DMP-g",
    "5 deg off": "5°-off",
}
_TITLES = {
    "funnel": "(a) same funnel",
    "funnel-tilted": "(b) tilted 15° about its rim",
    "funnel-shifted": "(c) shifted (30, -20) mm",
    "funnel-curved": "(d) curved funnel",
    "groove": "(e) groove",
}


def _style(label: str) -> tuple[str, str, str]:
    return next(v for k, v in _STYLE.items() if label.startswith(k))


def section(scene: Scene, axis: int, fixed_m: float, span: FloatArray) -> FloatArray:
    """Surface height along ``span`` on the ``axis`` (0: x, 1: y) line at ``fixed_m``."""
    heights = np.full(len(span), np.nan)
    for i, s in enumerate(span):
        best = np.nan
        for plate in scene.plates:
            n = plate.normal
            xy = [s, fixed_m] if axis == 0 else [fixed_m, s]
            z = (plate.offset_m - n[0] * xy[0] - n[1] * xy[1]) / n[2]
            point = np.array([xy[0], xy[1], z])
            if plate.covers(point, 1e-4) and not z <= best:
                best = z
        heights[i] = best
    return heights


def _draw_section(ax: Axes, data: E4Data, scene: Scene) -> None:
    axis = 1 if scene.name == "groove" else 0
    goal = scene.goal.point_m
    fixed = 0.0 if axis == 1 else float(goal[1])
    centre = float(goal[axis])
    span = centre + np.linspace(-0.075, 0.075, 601)
    surface = section(scene, axis, fixed, span)
    ax.fill_between(
        1e3 * span, 1e3 * surface, np.nanmin(1e3 * surface) - 15, color="0.85", ec="0.35", lw=1.5
    )
    for label, _, _ in controllers(scene.name, data.learned):
        colour, ls, marker = _style(label)
        for k, trace in enumerate(data.traces[(scene.name, label)]):
            path = 1e3 * trace.position_m
            ax.plot(
                path[:, axis],
                path[:, 2],
                color=colour,
                ls=ls,
                lw=1.8,
                label=label if k == 0 else None,
            )
            ax.plot(path[-1, axis], path[-1, 2], marker, color=colour, ms=7, mew=2)
            ax.plot(path[0, axis], path[0, 2], "o", mfc="white", mec="black", ms=6)
    ax.plot(
        1e3 * goal[axis],
        1e3 * goal[2],
        "*",
        color="gold",
        mec="black",
        ms=14,
        label="goal: rest point (funnels), rest line (groove)",
    )
    ax.set_aspect("equal")
    ax.set_xlabel(f"{'xy'[axis]} (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_ylim(np.nanmin(1e3 * surface) - 8, np.nanmax(1e3 * surface) + 12)
    ax.grid(visible=True, ls=":", color="gray")
    for baseline in _dmps(data, scene):
        ax.plot(
            1e3 * baseline.learned_goal_m[axis],
            1e3 * baseline.learned_goal_m[2],
            "s",
            color="tab:red",
            mfc="none",
            ms=10,
            mew=1.5,
        )
    ax.set_title(
        f"{_TITLES[scene.name]}\nsection {'y' if axis == 0 else 'x'} = "
        f"{1e3 * fixed:.0f} mm, two starts",
        fontsize=11,
    )


def _dmps(data: E4Data, scene: Scene) -> list[DmpBaseline]:
    learned = data.learned
    return (
        [learned.funnel_dmp, learned.groove_dmp] if scene.name == "groove" else [learned.funnel_dmp]
    )


def _draw_top(ax: Axes, data: E4Data, scene: Scene) -> None:
    starts = 1e3 * data.starts[scene.name]
    ax.plot(starts[:, 0], starts[:, 1], ".", color="0.55", ms=4, label="random starts")
    lines = []
    for run in (r for r in data.runs if r.scene == scene.name):
        colour, _, marker = _style(run.controller)
        final = 1e3 * run.final_m
        ax.plot(
            final[:, 0], final[:, 1], marker, color=colour, ms=5, mew=1.2, ls="none", mfc="none"
        )
        short = next(v for k, v in _TINY.items() if run.controller.startswith(k))
        lines.append(f"{short} {int(run.success.sum())}/{len(final)}")
    goal = 1e3 * scene.goal.point_m
    if scene.name == "groove":
        ax.axhline(goal[1], color="gold", lw=2.0)
        ax.set_xlim(-40, 40)
        ax.set_ylim(-60, 60)
    else:
        turn = np.linspace(0, 2 * np.pi, 100)
        ax.plot(goal[0] + 2 * np.cos(turn), goal[1] + 2 * np.sin(turn), color="gold", lw=1.5)
        ax.set_xlim(goal[0] - 90, goal[0] + 90)
        ax.set_ylim(goal[1] - 90, goal[1] + 90)
    ax.plot(*goal[:2], "*", color="gold", mec="black", ms=13)
    for baseline in _dmps(data, scene):
        ax.plot(
            *(1e3 * baseline.learned_goal_m[:2]), "s", color="tab:red", mfc="none", ms=11, mew=1.5
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.grid(visible=True, ls=":", color="gray")
    ax.set_title(
        "top view, where the runs ended; success:\n"
        + ", ".join(lines[:3])
        + ("\n" + ", ".join(lines[3:]) if lines[3:] else ""),
        fontsize=9,
    )


def _legend(fig: Figure, ax: Axes) -> None:
    handles, labels = ax.get_legend_handles_labels()
    handles += [
        Line2D([], [], marker="o", mfc="white", mec="black", ls="none"),
        Line2D([], [], marker="s", mfc="none", mec="tab:red", ls="none", ms=10),
        Line2D([], [], marker=".", color="0.55", ls="none"),
        Line2D([], [], color="gold", lw=2),
    ]
    labels += [
        "start",
        "DMP's learned goal",
        "random starts (top view)",
        "goal line / 2 mm success circle (top view)",
    ]
    fig.legend(handles, labels, loc="outside lower center", ncol=6, fontsize=10)


def trajectories_figure(data: E4Data, path: Path) -> Path:
    fig = Figure(figsize=(4.4 * len(SCENES), 10.5), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(2, len(SCENES))
    for col, name in enumerate(SCENES):
        scene = build_scene(name)
        _draw_section(grid[0, col], data, scene)
        _draw_top(grid[1, col], data, scene)
    _legend(fig, grid[0, SCENES.index("groove")])
    fig.suptitle(
        "Fig. 12 re-measured: the funnel primitive (2 perpendicular demonstrations on the "
        "straight funnel) against a stiff controller and a one-demonstration DMP",
        fontsize=13,
    )
    fig.savefig(path)
    return path


_SHORT = {
    "2-axis": "2-axis primitive",
    "groove": "groove primitive",
    "stiff": "stiff (0 axes)",
    "DMP (1 funnel": "DMP, funnel demo",
    "DMP (1 groove": "DMP, groove demo",
    "5 deg off": "direction 5° off",
}


def _draw_bands(ax: Axes, data: E4Data) -> None:
    """Success per start-distance band of every controller, one line per scene."""
    for run in data.runs:
        colour, ls, marker = _style(run.controller)
        edges = bands_m(run.scene)
        counts = band_counts(data.start_distance_m[run.scene], run.success, edges)
        mids = [50.0 * (lo + hi) for lo, hi in itertools.pairwise(edges)]  # cm
        rates = [100.0 * k / n if n else np.nan for k, n in counts]
        ax.plot(mids, rates, color=colour, ls=ls, marker=marker, ms=4, lw=1.0, alpha=0.6)
    for label, (colour, ls, marker) in _STYLE.items():
        ax.plot([], [], color=colour, ls=ls, marker=marker, label=_TINY[label])
    ax.axvline(6.0, color="0.4", ls=":", lw=1.0)
    ax.text(6.05, 50.0, "funnel demos", rotation=90, fontsize=8, color="0.4")
    ax.axvline(5.0, color="0.6", ls=":", lw=1.0)
    ax.text(5.05, 50.0, "groove demos", rotation=90, fontsize=8, color="0.6")
    ax.axhline(100.0 * GOAL_SUCCESS, color="green", ls="--", lw=1.0)
    ax.set_xlabel("start distance from the axis / line (cm, band middle)")
    ax.set_ylabel("success (%)")
    ax.set_ylim(-5.0, 105.0)
    ax.grid(visible=True, ls=":", color="gray")
    ax.legend(fontsize=8, loc="center left")
    ax.set_title("success by start distance, every scene and controller", fontsize=10)


def distance_figure(data: E4Data, path: Path) -> Path:
    """Final distance to the goal of every run (log scale); success by start distance."""
    fig = Figure(figsize=(19.0, 5.5), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax, bands_ax = fig.subplots(1, 2, width_ratios=[2.6, 1.0])
    _draw_bands(bands_ax, data)
    rng = np.random.default_rng(0)  # jitter of the dots only
    ticks, labels = [], []
    x = 0.0
    for name in SCENES:
        first = x
        for run in (r for r in data.runs if r.scene == name):
            colour, _, marker = _style(run.controller)
            values = np.maximum(1e3 * run.distance_m, 1e-3)
            ax.plot(
                x + rng.uniform(-0.25, 0.25, len(values)),
                values,
                marker,
                color=colour,
                mfc="none",
                ms=5,
                ls="none",
                alpha=0.7,
            )
            ax.plot([x - 0.35, x + 0.35], [np.median(values)] * 2, color="black", lw=2)
            ticks.append(x)
            labels.append(next(v for k, v in _SHORT.items() if run.controller.startswith(k)))
            x += 1.0
        ax.text(0.5 * (first + x - 1.0), 150.0, name, ha="center", fontsize=11)
        ax.axvline(x - 0.5, color="0.6", lw=0.8)
        x += 0.3
    ax.set_xticks(ticks, labels, fontsize=8, rotation=35, ha="right")
    ax.set_xlim(-0.6, x - 0.7)
    ax.set_yscale("log")
    ax.set_ylim(1e-3, 400.0)
    ax.axhline(2.0, color="green", ls="--", lw=1.2)
    ax.text(-0.5, 2.3, "success: within 2 mm", color="green", fontsize=9)
    ax.axhline(0.25, color="0.4", ls=":", lw=1.0)
    ax.text(-0.5, 0.28, "0.25 mm (docs)", color="0.4", fontsize=9)
    ax.set_ylabel("final distance to the goal (mm, log)")
    ax.grid(visible=True, axis="y", ls=":", color="gray")
    ax.set_title(
        f"E4: final distance to the goal, every run ({len(data.runs[0].success)} starts per "
        "scene, the same for every controller); black bar: median"
    )
    fig.savefig(path)
    return path
